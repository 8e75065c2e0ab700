//! `gagrasp refine`: descend the physics loss on every grasp of a file: the paper's L_phys plus the
//! penetration penalty a3 L_pen (`diffphys::PhysConfig::refinement`), so that refinement does not push
//! the fingers into the object.

use diffphys::job::{run_refine, RefineJob, RefineSettings};
use geom::check_output_path;
use std::path::PathBuf;
use std::process::ExitCode;

fn defaults() -> RefineSettings {
    RefineSettings::default()
}

/// Options of `gagrasp refine` (the loss is L_phys + 0.1 L_pen, the paper's L_phys with a penetration
/// penalty; guidance during sampling uses the paper's L_phys alone).
#[derive(clap::Args)]
pub struct Args {
    /// Input grasp file (the project's JSON, its .npz form, or MultiDex .pt).
    #[arg(long)]
    grasps: PathBuf,
    /// Object mesh (STL, OBJ or PLY, metres, the grasps' object frame).
    #[arg(long)]
    object: PathBuf,
    /// Gradient steps.
    #[arg(long, default_value_t = defaults().iters)]
    iters: usize,
    /// Output grasp file, the project's JSON (checked before the work, written atomically).
    #[arg(long)]
    out: PathBuf,
    /// Step size (default 1e-3).
    #[arg(long)]
    step: Option<f64>,
    /// Resolution of the object's signed distance grid along its longest side.
    #[arg(long, default_value_t = defaults().sdf_resolution)]
    sdf_resolution: usize,
    /// Directory where signed distance grids are cached between runs.
    #[arg(long)]
    sdf_cache: Option<PathBuf>,
}

/// Refines, writes the output file and prints the loss before and after.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if !args
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    {
        anyhow::bail!(
            "--out {}: the refined grasps are written as the project's JSON grasp file; give a .json path",
            args.out.display()
        );
    }
    check_output_path(&args.out)?;
    let report = run_refine(&RefineJob {
        grasps: args.grasps,
        object: args.object,
        out: args.out.clone(),
        settings: RefineSettings {
            iters: args.iters,
            step: args.step,
            sdf_resolution: args.sdf_resolution,
            sdf_cache: args.sdf_cache,
        },
    })?;
    println!("{:<14} {:>12} {:>12}", "refined", "before", "after");
    println!(
        "{:<14} {:>12.5} {:>12.5}",
        "mean L_phys", report.mean_loss_before, report.mean_loss_after
    );
    println!(
        "{:<14} {:>12.5} {:>12.5}",
        "mean L_stab", report.mean_stability_before, report.mean_stability_after
    );
    println!(
        "{:<14} {:>12.2} {:>12.2}",
        "mean depth mm",
        1e3 * report.mean_depth_before,
        1e3 * report.mean_depth_after
    );
    println!("{} grasps written to {}", report.grasps, args.out.display());
    Ok(ExitCode::SUCCESS)
}
