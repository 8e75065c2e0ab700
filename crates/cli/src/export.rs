//! `gagrasp export-mjcf`: one grasp as a self-contained MuJoCo scene (sim::mjcf), for MuJoCo's
//! viewer or `mujoco.MjModel.from_xml_path`.

use crate::choice;
use crate::output::write_atomically;
use anyhow::{bail, Context};
use std::path::PathBuf;
use std::process::ExitCode;

/// The scene's file name inside `--out`.
pub const SCENE_FILE: &str = "scene.xml";

/// Options of `gagrasp export-mjcf`.
#[derive(clap::Args)]
pub struct Args {
    /// Grasp file (.json, .npz, .npy or MultiDex .pt).
    #[arg(long)]
    grasps: PathBuf,
    /// Object mesh (STL, OBJ or PLY, metres, the grasps' object frame).
    #[arg(long)]
    object: PathBuf,
    /// The grasp to export (its position in the file).
    #[arg(long)]
    index: usize,
    /// Output directory (created if missing; its parent must exist): gets scene.xml.
    #[arg(long)]
    out: PathBuf,
    /// The protocol variant whose density, friction, torque limits and squeeze the scene carries.
    #[arg(long, default_value = "strict", value_parser = choice::parser::<sim::Protocol>())]
    protocol: sim::Protocol,
    /// A URDF hand instead of the built-in ShadowHand.
    #[arg(long)]
    hand: Option<PathBuf>,
    /// Directory where convex decompositions of objects are cached.
    #[arg(long)]
    cache_dir: Option<PathBuf>,
}

/// Builds the scene, then writes it (nothing is written when an input is bad).
pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let parent = match args.out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !parent.is_dir() {
        bail!(
            "--out {}: {} is not an existing directory",
            args.out.display(),
            parent.display()
        );
    }
    let hand = sim::job::load_hand(args.hand.as_deref())?;
    let set = sim::grasp_input::read_grasps(&args.grasps, &hand)?;
    let Some(grasp) = set.grasps.get(args.index) else {
        bail!(
            "--index {}: {} holds {} grasps",
            args.index,
            args.grasps.display(),
            set.grasps.len()
        );
    };
    let name = set
        .objects
        .get(args.index)
        .cloned()
        .flatten()
        .unwrap_or_else(|| {
            args.object
                .file_stem()
                .map_or_else(|| "object".into(), |s| s.to_string_lossy().into_owned())
        });
    let cache = match &args.cache_dir {
        Some(d) => sim::DecompositionCache::with_dir(d),
        None => sim::DecompositionCache::in_memory(),
    };
    let object = sim::ObjectModel::load(name, &args.object, &cache)?;
    let evaluator = sim::Evaluator::new(args.protocol, sim::protocol::PUSH_STEPS, hand)?;
    let scene = evaluator.mjcf(&object, args.index, grasp)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create output directory {}", args.out.display()))?;
    let path = args.out.join(SCENE_FILE);
    write_atomically(&path, scene.xml.as_bytes())?;
    println!(
        "{}: grasp {} on {} ({} finger actuators), keyframe \"grasp\"",
        path.display(),
        args.index,
        object.name(),
        scene.joints.len()
    );
    Ok(ExitCode::SUCCESS)
}
