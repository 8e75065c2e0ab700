//! An evaluation job (`gagrasp eval`): read a grasp file, resolve and load each grasp's object mesh,
//! evaluate everything in parallel and build the report. A fault of a whole input (the file, an
//! object's mesh) fails the run before any grasp is simulated; a fault of one grasp becomes its row's
//! error.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hand::HandModel;

use crate::error::{Result, SimError};
use crate::evaluator::Evaluator;
use crate::grasp_input::{read_grasps, GraspInput};
use crate::object::{DecompositionCache, ObjectModel};
use crate::physics::Engine;
use crate::protocol::{Protocol, ProtocolParams, MAX_PENETRATION_MM, PUSH_STEPS};
use crate::report::{EvalReport, GraspReport};

/// An evaluation job (`gagrasp eval`).
#[derive(Debug, Clone, PartialEq)]
pub struct EvalJob {
    /// Grasp file (.json, .npz, .npy, .pt).
    pub grasps: PathBuf,
    /// One mesh for every grasp the file does not attribute (or for all, without `objects`).
    pub object: Option<PathBuf>,
    /// Folder of MultiDex meshes: object `dataset+name` is `DIR/dataset/name/name.stl`.
    pub objects: Option<PathBuf>,
    pub protocol: Protocol,
    /// Steps per push direction ([`PUSH_STEPS`] by default).
    pub steps: usize,
    /// A hand URDF; the built-in ShadowHand when `None`.
    pub hand: Option<PathBuf>,
    /// Folder for cached convex decompositions.
    pub cache_dir: Option<PathBuf>,
    /// Penetration bound (mm) of the clean verdict.
    pub max_penetration_mm: f64,
    /// The physics engine.
    pub engine: Engine,
}

impl EvalJob {
    /// A job with the defaults ([`PUSH_STEPS`], built-in hand, no disk cache, 2 mm clean bound,
    /// Rapier).
    pub fn new(grasps: impl Into<PathBuf>, protocol: Protocol) -> Self {
        EvalJob {
            grasps: grasps.into(),
            object: None,
            objects: None,
            protocol,
            steps: PUSH_STEPS,
            hand: None,
            cache_dir: None,
            max_penetration_mm: MAX_PENETRATION_MM,
            engine: Engine::Rapier,
        }
    }
}

/// The mesh path of a MultiDex object name under `dir`.
pub fn multidex_mesh_path(dir: &Path, name: &str) -> PathBuf {
    let (dataset, object) = name.split_once('+').unwrap_or(("", name));
    dir.join(dataset).join(object).join(format!("{object}.stl"))
}

/// Names of the built-in hands `--hand` accepts besides a URDF file.
pub const BUILTIN_HANDS: [&str; 1] = ["shadowhand"];

/// Loads the hand: a built-in one by name (`shadowhand`, the default), or a URDF file (meshes read
/// as Y-up decimetres when under `sr_grasp_description`). A value that is neither a built-in name
/// nor an existing file is refused with the names that are known.
pub fn load_hand(path: Option<&Path>) -> Result<HandModel> {
    match path {
        None => Ok(HandModel::shadowhand()?),
        Some(p) if p.as_os_str() == BUILTIN_HANDS[0] => Ok(HandModel::shadowhand()?),
        Some(p) if !p.exists() && p.extension().is_none() => {
            Err(SimError::InvalidArgument(format!(
                "unknown hand name {:?}: the built-in hands are {}; otherwise give a URDF file",
                p.display().to_string(),
                BUILTIN_HANDS.join(", ")
            )))
        }
        Some(p) => {
            let axes = if p.to_string_lossy().contains("sr_grasp_description") {
                hand::MeshAxes::YUp
            } else {
                hand::MeshAxes::AsIs
            };
            let options = hand::HandOptions {
                mesh_axes: axes,
                ..hand::HandOptions::default()
            };
            Ok(HandModel::from_urdf_file(p, &options)?)
        }
    }
}

/// Runs the evaluation `args` describes. Every input is checked before the first grasp is
/// simulated: an unreadable grasp file or one with no grasps, grasps naming several objects with
/// only one `--object` mesh, an object whose mesh is missing or unusable, each fails the whole run
/// naming the input. A run in which no grasp could be evaluated fails too, with the count and the
/// first reasons ([`EvalReport::error_summary`]).
pub fn run_eval(args: &EvalJob) -> Result<EvalReport> {
    check_settings(args)?;
    let hand = load_hand(args.hand.as_deref())?;
    let set = read_grasps(&args.grasps, &hand)?;
    evaluate_checked(args, hand, set)
}

/// Refuses settings no evaluation can run with: an engine this build lacks, no object, or a clean
/// bound that is not a finite depth >= 0.
fn check_settings(args: &EvalJob) -> Result<()> {
    args.engine.check_available()?;
    if args.object.is_none() && args.objects.is_none() {
        return Err(SimError::InvalidArgument(
            "give --object MESH or --objects DIR".into(),
        ));
    }
    if !(args.max_penetration_mm >= 0.0 && args.max_penetration_mm.is_finite()) {
        return Err(SimError::InvalidArgument(format!(
            "--max-penetration-mm {}: expected a finite depth >= 0",
            args.max_penetration_mm
        )));
    }
    Ok(())
}

/// [`run_eval`] on grasps already read for `hand` (rows given in memory, say): `args.grasps` only
/// names them in messages.
pub fn evaluate_input(args: &EvalJob, hand: HandModel, set: GraspInput) -> Result<EvalReport> {
    check_settings(args)?;
    evaluate_checked(args, hand, set)
}

fn evaluate_checked(args: &EvalJob, hand: HandModel, set: GraspInput) -> Result<EvalReport> {
    if set.grasps.is_empty() {
        return Err(SimError::GraspFile {
            path: args.grasps.clone(),
            message: "the file holds no grasps".into(),
        });
    }
    if let (Some(mesh), None) = (&args.object, &args.objects) {
        let named: std::collections::BTreeSet<&str> =
            set.objects.iter().flatten().map(String::as_str).collect();
        if named.len() > 1 {
            let list: Vec<&str> = named.iter().copied().take(4).collect();
            return Err(SimError::InvalidArgument(format!(
                "{} names {} objects ({}{}) but --object gives the one mesh {}: give --objects DIR",
                args.grasps.display(),
                named.len(),
                list.join(", "),
                if named.len() > list.len() {
                    ", ..."
                } else {
                    ""
                },
                mesh.display()
            )));
        }
    }
    let evaluator = Evaluator::with_params(
        ProtocolParams {
            max_penetration_mm: args.max_penetration_mm,
            ..args.protocol.params(args.steps)
        },
        hand,
    )?
    .on(args.engine)?;
    let cache = match &args.cache_dir {
        Some(d) => DecompositionCache::with_dir(d),
        None => DecompositionCache::in_memory(),
    };
    // group grasp indices by mesh path, keeping the file's object name for reports
    let mut groups: BTreeMap<PathBuf, (String, Vec<usize>)> = BTreeMap::new();
    for (i, name) in set.objects.iter().enumerate() {
        let (path, label) = match (name, &args.objects, &args.object) {
            (Some(n), Some(dir), _) => (multidex_mesh_path(dir, n), n.clone()),
            (_, _, Some(mesh)) => (
                mesh.clone(),
                name.clone().unwrap_or_else(|| object_label(mesh)),
            ),
            _ => {
                return Err(SimError::InvalidArgument(format!(
                    "grasp {i} of {} names no object and no --object mesh was given",
                    args.grasps.display()
                )))
            }
        };
        groups
            .entry(path)
            .or_insert_with(|| (label, Vec::new()))
            .1
            .push(i);
    }
    let objects = groups
        .iter()
        .map(|(path, (label, indices))| {
            ObjectModel::load(label.clone(), path, &cache).map(|object| (object, indices))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut rows: Vec<GraspReport> = Vec::with_capacity(set.grasps.len());
    for (object, indices) in &objects {
        let grasps = indices.iter().map(|&i| set.grasps[i].as_slice());
        let mut out = evaluator.evaluate(object, grasps, 0);
        for (row, &i) in out.iter_mut().zip(indices.iter()) {
            row.index = i;
        }
        rows.extend(out);
    }
    rows.sort_by_key(|r| r.index);
    let report = evaluator.report(rows);
    if report.errors == report.n {
        return Err(SimError::NothingScored(
            report.error_summary().unwrap_or_default(),
        ));
    }
    Ok(report)
}

fn object_label(mesh: &Path) -> String {
    mesh.file_stem().map_or_else(
        || mesh.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}
