//! `gagrasp train` and `gagrasp sample`: the GAGrasp diffusion model.

use std::process::ExitCode;

/// Trains (or resumes) a model and prints what it did.
pub fn train(args: &model::cli::TrainArgs) -> anyhow::Result<ExitCode> {
    let outcome = model::cli::run_train(args)?;
    let s = &outcome.summary;
    println!(
        "trained a {}-parameter model on {} grasps of {} objects: steps {}..{}, {:.2} s/step",
        outcome.parameters,
        outcome.grasps,
        outcome.objects,
        s.first_step,
        s.last_step,
        s.seconds_per_step
    );
    if let (Some(first), Some(last)) = (s.losses.first(), s.losses.last()) {
        println!("loss {first:.4} -> {last:.4}");
    }
    println!("checkpoint {}", s.checkpoint.display());
    Ok(ExitCode::SUCCESS)
}

/// Samples grasps for one object and prints where they went.
pub fn sample(args: &model::cli::SampleArgs) -> anyhow::Result<ExitCode> {
    let outcome = model::cli::run_sample(args)?;
    for w in &outcome.warnings {
        eprintln!("warning: {w}");
    }
    println!(
        "{} grasps written to {} and {}",
        outcome.grasps.len(),
        outcome.json.display(),
        outcome.pt.display()
    );
    Ok(ExitCode::SUCCESS)
}
