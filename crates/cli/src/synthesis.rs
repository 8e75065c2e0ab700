//! `gagrasp synth`: synthesise a simulation-validated grasp dataset.

use std::process::ExitCode;

/// Runs (or resumes) a synthesis job and prints its summary.
pub fn run(args: &synth::cli::SynthArgs) -> anyhow::Result<ExitCode> {
    let s = synth::cli::run_synth(args)?;
    println!(
        "{} grasps on {} objects ({} complete), {:.0} CPU-s",
        s.grasps, s.objects, s.complete_objects, s.cpu_seconds
    );
    let show = |v: Option<f64>, unit: &str| {
        v.map_or_else(|| "n/a".to_string(), |v| format!("{v:.3}{unit}"))
    };
    println!(
        "accepted per CPU-hour {}",
        show(s.accepted_per_cpu_hour, "")
    );
    println!(
        "isaac pass rate {}, strict success {}",
        show(s.isaac_pass_rate, ""),
        show(s.strict_success_rate, "")
    );
    println!("diversity {}", show(s.diversity_rad, " rad"));
    println!("manifest {}", s.manifest.display());
    Ok(ExitCode::SUCCESS)
}
