//! `gagrasp`: SE(3)-equivariant geometric-algebra diffusion for dexterous grasping.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod alloc;
mod bench;
mod choice;
mod demo;
mod diffusion;
mod eval;
mod experiment;
mod export;
mod output;
mod progress;
mod refine;
mod sampling;
mod selftest;
mod shipped;
mod synthesis;
mod view;

/// Generate, refine and evaluate ShadowHand grasps with a GATr diffusion model.
#[derive(Parser)]
#[command(name = "gagrasp", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the whole pipeline on a built-in object with the shipped checkpoint: sample grasps with
    /// physics guidance, evaluate them in both variants, write grasps (JSON, NPZ, .pt), reports, a
    /// PNG and an HTML viewer. Needs no data files and no network.
    ///
    /// Example: gagrasp demo --out demo_out --n 32 --seed 0
    Demo(demo::Args),
    /// Time this build on this machine: sampling latency (with and without guidance), the physics
    /// loss and gradient, evaluator throughput, training throughput and peak memory, as a table.
    ///
    /// Example: gagrasp bench --repeats 5 --json
    Bench(bench::Args),
    /// Run one of the paper's experiments (data efficiency, OOD poses, refinement, lambda sweep,
    /// parameter counts, success against object size) and write a Markdown report with PNG plots.
    ///
    /// Example: gagrasp experiment lambda-sweep --data data/synth --n 64 --out docs/results
    Experiment(experiment::Args),
    /// Check this build on this machine: the G(3,0,1) algebra's identities and equivariance under
    /// random Pin(3,0,1) elements, and the SIMD kernels against the scalar products.
    ///
    /// Example: gagrasp selftest --seed 7 --trials 2000 --json report.json
    Selftest(selftest::Args),
    /// Refine grasps by gradient descent on the differentiable-physics loss
    /// L_phys = L_stability + 0.01 L_range + 10 L_limit (paper section 4.3) plus 0.1 L_pen, a
    /// penetration penalty (sampling guidance uses the paper's L_phys alone).
    ///
    /// Example: gagrasp refine --grasps grasps.json --object apple.stl --iters 100 --out refined.json
    Refine(refine::Args),
    /// Score grasps in the physics evaluator: success (six pushes), diversity, penetration, contacts.
    ///
    /// Example: gagrasp eval --grasps grasps.json --object apple.stl --protocol isaac --json report.json
    Eval(eval::Args),
    /// Write one grasp as a self-contained MuJoCo scene (MJCF): the hand's collision shapes, the
    /// object's convex decomposition, the protocol's actuators aiming at the squeeze targets and the
    /// grasp as the keyframe "grasp", for MuJoCo's viewer or mujoco.MjModel.from_xml_path.
    ///
    /// Example: gagrasp export-mjcf --grasps grasps.json --object apple.stl --index 0 --out scene
    #[command(name = "export-mjcf")]
    ExportMjcf(export::Args),
    /// Synthesise a MultiDex-like, simulation-validated grasp dataset (resumable, shardable).
    ///
    /// Example: gagrasp synth --objects ../shared/data/multidex/objects --split ../shared/data/multidex/split_train_validate_objects.json --per-object 250 --seed 0 --out data/synth --resume
    Synth(synthesis::Args),
    /// Train the GAGrasp diffusion model (or resume a run) on a grasp dataset directory.
    ///
    /// Example: gagrasp train --data data/synth --out runs/gagrasp --seed 0
    Train(diffusion::TrainArgs),
    /// Sample grasps for an object from a trained checkpoint, optionally guided by the physics loss.
    ///
    /// Example: gagrasp sample --object apple.stl --n 64 --guidance 1.0 --seed 0 --out samples
    Sample(diffusion::SampleArgs),
    /// Write an offline HTML viewer of grasps on an object (3D, orbit/zoom, a selector over grasps,
    /// success/penetration/contacts from an eval report), and optionally a PNG of one grasp.
    ///
    /// Example: gagrasp view --grasps grasps.json --object apple.stl --report eval.json --out page.html --png grasp.png --index 0
    View(view::Args),
}

fn main() -> ExitCode {
    alloc::retain_freed_memory();
    let cli = Cli::parse();
    gatr::threads::single_candle_pool();
    let result = match cli.command {
        Command::Demo(args) => demo::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Experiment(args) => experiment::run(&args),
        Command::Selftest(args) => selftest::run(&args),
        Command::Refine(args) => refine::run(args),
        Command::Eval(args) => eval::run(&args),
        Command::ExportMjcf(args) => export::run(&args),
        Command::Synth(args) => synthesis::run(&args),
        Command::Train(args) => diffusion::train(&args),
        Command::Sample(args) => diffusion::sample(&args),
        Command::View(args) => view::run(&args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {}", describe(&err));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, each cause shown once: library errors often already quote their
/// source in their own message, and repeating it would only add noise.
fn describe(err: &anyhow::Error) -> String {
    let mut text = err.to_string();
    for cause in err.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text.push_str(": ");
            text.push_str(&cause);
        }
    }
    text
}
