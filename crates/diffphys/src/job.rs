//! A refinement job (`gagrasp refine`): read a grasp file and an object mesh, refine, write the result.

use std::path::{Path, PathBuf};

use geom::SdfCache;
use hand::io::{GraspFile, MultiDexFile};
use hand::{Grasp, GraspSet, HandModel};

use crate::error::{DiffPhysError, Result};
use crate::field::{FieldOptions, ObjectField};
use crate::phys::{PhysConfig, PhysLoss};
use crate::refine::{refine, RefineOptions};

/// A refinement job (`gagrasp refine`).
#[derive(Debug, Clone, PartialEq)]
pub struct RefineJob {
    /// Input grasp file (the project's JSON grasp file, [`hand::io::GraspFile`]).
    pub grasps: PathBuf,
    /// Object mesh (STL, OBJ or PLY, metres, object frame of the grasps).
    pub object: PathBuf,
    /// Gradient steps `K`.
    pub iters: usize,
    /// Output grasp file (written atomically).
    pub out: PathBuf,
    /// Step size `η` (default [`RefineOptions::default`]'s).
    pub step: Option<f64>,
    /// SDF grid resolution along the longest side.
    pub sdf_resolution: usize,
    /// Directory of the SDF cache, if any.
    pub sdf_cache: Option<PathBuf>,
}

/// What `run_refine` did.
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
    pub out: PathBuf,
}

/// Runs `gagrasp refine` with the built-in ShadowHand: descends [`PhysConfig::refinement`] (the paper's
/// `L_phys` plus the penetration penalty `a3 L_pen`). The output keeps the input file's objects and
/// extra fields, with the grasps replaced (joints in the hand's order). Any grasp that cannot be
/// evaluated fails the command with an error naming it.
pub fn run_refine(args: &RefineJob) -> Result<RefineReport> {
    let hand = HandModel::shadowhand()?;
    let mut file = read_grasp_file(&args.grasps, &hand)?;
    let source = args.grasps.display().to_string();
    let set = file.grasps_for(&hand, &source)?;
    if set.is_empty() {
        return Err(DiffPhysError::GraspFile {
            path: args.grasps.clone(),
            message: "contains no grasps".into(),
        });
    }
    for (i, g) in set.iter().enumerate() {
        if let Some((j, q, lo, hi)) = hand.limits().beyond_tolerance(&g[9..]) {
            return Err(DiffPhysError::GraspFile {
                path: args.grasps.clone(),
                message: format!(
                    "grasp {i}: joint {} = {q:.4} is outside its limits [{lo:.4}, {hi:.4}] by more than {}",
                    hand.joint_names()[j],
                    hand::JOINT_LIMIT_TOLERANCE
                ),
            });
        }
    }
    let grasps = set
        .iter()
        .map(|g| Grasp::from_slice(g, hand.dof()))
        .collect::<hand::Result<Vec<_>>>()?;
    let mesh = geom::load_mesh(&args.object)?;
    let options = FieldOptions {
        resolution: args.sdf_resolution,
        ..FieldOptions::default()
    };
    let field = match &args.sdf_cache {
        Some(dir) => ObjectField::from_mesh_cached(&mesh, &options, &SdfCache::new(dir))?,
        None => ObjectField::from_mesh(&mesh, &options)?,
    };
    let loss = PhysLoss::new(&field, &hand, PhysConfig::refinement())?;
    let mut ro = RefineOptions {
        iters: args.iters,
        ..RefineOptions::default()
    };
    if let Some(step) = args.step {
        ro.step = step;
    }
    let outcomes = refine(&loss, &grasps, &ro)?
        .into_iter()
        .collect::<Result<Vec<_>>>()?;
    let n = outcomes.len() as f64;
    let mean =
        |f: &dyn Fn(&crate::refine::RefineOutcome) -> f64| outcomes.iter().map(f).sum::<f64>() / n;
    let report = RefineReport {
        grasps: outcomes.len(),
        mean_loss_before: mean(&|o| o.before.loss),
        mean_loss_after: mean(&|o| o.after.loss),
        mean_stability_before: mean(&|o| o.before.stability),
        mean_stability_after: mean(&|o| o.after.stability),
        mean_depth_before: mean(&|o| o.before.max_depth),
        mean_depth_after: mean(&|o| o.after.max_depth),
        out: args.out.clone(),
    };
    file.joint_names = hand.joint_names().iter().map(|s| s.to_string()).collect();
    file.grasps = outcomes.into_iter().map(|o| o.grasp.to_vec()).collect();
    file.write(&args.out)?;
    Ok(report)
}

/// Reads a grasp file by its extension: the project's JSON, its `.npz` form, or a MultiDex `.pt`
/// (whose grasps are in `hand`'s joint order and name their objects).
fn read_grasp_file(path: &Path, hand: &HandModel) -> Result<GraspFile> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    Ok(match ext.as_str() {
        "npz" => GraspFile::read_npz(path)?,
        "pt" => {
            let pt = MultiDexFile::read(path, hand.grasp_dim())?;
            let rows: Vec<&[f64]> = pt.items.iter().map(|i| i.q.as_slice()).collect();
            let objects = pt.items.iter().map(|i| i.object.clone()).collect();
            GraspFile::new(hand, &GraspSet::from_rows(hand.dof(), rows)?, objects)
        }
        "json" => GraspFile::read(path)?,
        other => {
            return Err(DiffPhysError::GraspFile {
                path: path.to_path_buf(),
                message: format!(
                    "unsupported grasp file extension {other:?} (expected .json, .npz or .pt)"
                ),
            })
        }
    })
}
