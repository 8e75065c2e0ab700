//! A refinement job (`gagrasp refine`): read a grasp file and an object mesh, refine, write the result.
//! [`refine_set`] is the same refinement on grasps and a mesh in memory.

use std::path::PathBuf;

use geom::SdfCache;
use hand::io::read_grasp_file;
use hand::{Grasp, GraspSet, HandModel};

use crate::error::{DiffPhysError, Result};
use crate::field::{FieldOptions, ObjectField};
use crate::phys::{PhysConfig, PhysLoss};
use crate::refine::{refine, RefineOptions, RefineOutcome};

/// How to refine: `gagrasp refine`'s settings, with its defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct RefineSettings {
    /// Gradient steps `K`.
    pub iters: usize,
    /// Step size `η` (default [`RefineOptions::default`]'s).
    pub step: Option<f64>,
    /// SDF grid resolution along the longest side.
    pub sdf_resolution: usize,
    /// Directory of the SDF cache, if any.
    pub sdf_cache: Option<PathBuf>,
}

impl Default for RefineSettings {
    /// [`RefineOptions::default`]'s steps and step size on [`FieldOptions::default`]'s grid, no cache.
    fn default() -> Self {
        RefineSettings {
            iters: RefineOptions::default().iters,
            step: None,
            sdf_resolution: FieldOptions::default().resolution,
            sdf_cache: None,
        }
    }
}

/// A refinement job (`gagrasp refine`).
#[derive(Debug, Clone, PartialEq)]
pub struct RefineJob {
    /// Input grasp file (the project's JSON, its `.npz` form or MultiDex `.pt`,
    /// [`hand::io::read_grasp_file`]).
    pub grasps: PathBuf,
    /// Object mesh (STL, OBJ or PLY, metres, object frame of the grasps).
    pub object: PathBuf,
    /// Output grasp file (written atomically).
    pub out: PathBuf,
    pub settings: RefineSettings,
}

/// What a refinement did.
#[derive(Debug, Clone, PartialEq)]
pub struct RefineReport {
    pub grasps: usize,
    /// Mean `L_phys` before and after (at the final padding).
    pub mean_loss_before: f64,
    pub mean_loss_after: f64,
    /// Mean `L_stability` before and after.
    pub mean_stability_before: f64,
    pub mean_stability_after: f64,
    /// Mean over grasps of the deepest hand point inside the object field (m), before and after.
    pub mean_depth_before: f64,
    pub mean_depth_after: f64,
}

/// Refined grasps (the input's order) and the report.
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    pub grasps: GraspSet,
    pub report: RefineReport,
}

/// Runs `gagrasp refine` with the built-in ShadowHand ([`refine_set`]). The output keeps the input
/// file's objects and extra fields, with the grasps replaced (joints in the hand's order).
pub fn run_refine(args: &RefineJob) -> Result<RefineReport> {
    let hand = HandModel::shadowhand()?;
    let mut file = read_grasp_file(&args.grasps, &hand)?;
    let set = file.grasps_for(&hand, &args.grasps.display().to_string())?;
    if set.is_empty() {
        return Err(DiffPhysError::GraspFile {
            path: args.grasps.clone(),
            message: "contains no grasps".into(),
        });
    }
    check_joint_limits(&hand, &set).map_err(|e| DiffPhysError::GraspFile {
        path: args.grasps.clone(),
        message: e.to_string(),
    })?;
    let mesh = geom::load_mesh(&args.object)?;
    let refined = refine_set(&hand, &set, &mesh, &args.settings)?;
    file.joint_names = hand.joint_names().iter().map(|s| s.to_string()).collect();
    file.grasps = refined.grasps.iter().map(<[f64]>::to_vec).collect();
    file.write(&args.out)?;
    Ok(refined.report)
}

/// Refuses a grasp with a joint outside its limits by more than [`hand::JOINT_LIMIT_TOLERANCE`],
/// naming the grasp and the joint.
pub fn check_joint_limits(hand: &HandModel, set: &GraspSet) -> Result<()> {
    for (i, g) in set.iter().enumerate() {
        if let Some((j, q, lo, hi)) = hand.limits().beyond_tolerance(&g[9..]) {
            return Err(DiffPhysError::grasp(
                i,
                format!(
                    "joint {} = {q:.4} is outside its limits [{lo:.4}, {hi:.4}] by more than {}",
                    hand.joint_names()[j],
                    hand::JOINT_LIMIT_TOLERANCE
                ),
            ));
        }
    }
    Ok(())
}

/// Descends [`PhysConfig::refinement`] (the paper's `L_phys` plus the penetration penalty
/// `a3 L_pen`) on every grasp of `set` (`hand`'s joint order) against `mesh`. A grasp with a joint
/// beyond its limits ([`check_joint_limits`]) or one that cannot be evaluated fails the whole call
/// with an error naming it.
pub fn refine_set(
    hand: &HandModel,
    set: &GraspSet,
    mesh: &geom::Mesh,
    settings: &RefineSettings,
) -> Result<Refined> {
    if set.is_empty() {
        return Err(DiffPhysError::config(
            "grasps",
            "there are no grasps to refine",
        ));
    }
    check_joint_limits(hand, set)?;
    let grasps = set
        .iter()
        .map(|g| Grasp::from_slice(g, hand.dof()))
        .collect::<hand::Result<Vec<_>>>()?;
    let options = FieldOptions {
        resolution: settings.sdf_resolution,
        ..FieldOptions::default()
    };
    let field = match &settings.sdf_cache {
        Some(dir) => ObjectField::from_mesh_cached(mesh, &options, &SdfCache::new(dir))?,
        None => ObjectField::from_mesh(mesh, &options)?,
    };
    let loss = PhysLoss::new(&field, hand, PhysConfig::refinement())?;
    let mut ro = RefineOptions {
        iters: settings.iters,
        ..RefineOptions::default()
    };
    if let Some(step) = settings.step {
        ro.step = step;
    }
    let outcomes = refine(&loss, &grasps, &ro)?
        .into_iter()
        .collect::<Result<Vec<_>>>()?;
    let n = outcomes.len() as f64;
    let mean = |f: &dyn Fn(&RefineOutcome) -> f64| outcomes.iter().map(f).sum::<f64>() / n;
    let report = RefineReport {
        grasps: outcomes.len(),
        mean_loss_before: mean(&|o| o.before.loss),
        mean_loss_after: mean(&|o| o.after.loss),
        mean_stability_before: mean(&|o| o.before.stability),
        mean_stability_after: mean(&|o| o.after.stability),
        mean_depth_before: mean(&|o| o.before.max_depth),
        mean_depth_after: mean(&|o| o.after.max_depth),
    };
    let rows: Vec<Vec<f64>> = outcomes.into_iter().map(|o| o.grasp.to_vec()).collect();
    Ok(Refined {
        grasps: GraspSet::from_rows(hand.dof(), &rows)?,
        report,
    })
}
