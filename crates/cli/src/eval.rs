//! `gagrasp eval`: score grasps in the physics evaluator.

use crate::choice;
use crate::output::write_atomically;
use geom::check_output_path;
use std::path::PathBuf;
use std::process::ExitCode;

/// Options of `gagrasp eval`.
#[derive(clap::Args)]
pub struct Args {
    /// Grasp file (.json, .npz, .npy or MultiDex .pt).
    #[arg(long)]
    grasps: PathBuf,
    /// Mesh of the object for grasps the file does not attribute to a named object.
    #[arg(long)]
    object: Option<PathBuf>,
    /// MultiDex objects directory ({contactdb,ycb}/NAME/NAME.stl) for grasps named by object.
    #[arg(long)]
    objects: Option<PathBuf>,
    /// Protocol variant.
    #[arg(long, value_parser = choice::parser::<sim::Protocol>())]
    protocol: sim::Protocol,
    /// Simulation steps per push direction (GenDexGrasp's code uses 50, the GAGrasp paper 60).
    #[arg(long, default_value_t = sim::protocol::PUSH_STEPS)]
    steps: usize,
    /// A URDF hand instead of the built-in ShadowHand.
    #[arg(long)]
    hand: Option<PathBuf>,
    /// Directory where convex decompositions of objects are cached.
    #[arg(long)]
    cache_dir: Option<PathBuf>,
    /// Also write the full report as JSON to this file (its directory is checked before the work).
    #[arg(long)]
    json: Option<PathBuf>,
    /// A successful grasp is clean when its hand lies at most this deep inside the object (mm).
    #[arg(long, default_value_t = sim::protocol::MAX_PENETRATION_MM)]
    max_penetration_mm: f64,
    /// The physics engine that steps the test.
    #[arg(long, default_value = "rapier", value_parser = choice::parser::<sim::Engine>())]
    engine: sim::Engine,
}

/// Evaluates, prints the per-object table and writes the JSON report.
pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    if let Some(path) = &args.json {
        check_output_path(path)?;
    }
    let mut eval = sim::job::EvalJob::new(&args.grasps, args.protocol);
    eval.object = args.object.clone();
    eval.objects = args.objects.clone();
    eval.steps = args.steps;
    eval.hand = args.hand.clone();
    eval.cache_dir = args.cache_dir.clone();
    eval.max_penetration_mm = args.max_penetration_mm;
    eval.engine = args.engine;
    let report = sim::job::run_eval(&eval)?;
    print!("{}", report.table());
    if let Some(summary) = report.error_summary() {
        eprintln!("warning: {summary}");
    }
    if let Some(path) = &args.json {
        write_atomically(path, report.to_json().as_bytes())?;
    }
    Ok(ExitCode::SUCCESS)
}
