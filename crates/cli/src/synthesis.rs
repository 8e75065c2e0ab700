//! `gagrasp synth`: synthesise a simulation-validated grasp dataset.

use crate::progress::CountBar;
use std::path::PathBuf;
use std::process::ExitCode;
use synth::pipeline::{run_synth, DatasetRun};

/// The defaults of `gagrasp synth`, owned by [`DatasetRun::new`].
fn defaults() -> DatasetRun {
    DatasetRun::new("", "", 0, "")
}

/// Arguments of `gagrasp synth`.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct Args {
    /// Folder of MultiDex meshes (`DIR/<dataset>/<name>/<name>.stl`).
    #[arg(long)]
    objects: PathBuf,
    /// Split file: `{"train": [...], "validate" | "test": [...]}`.
    #[arg(long)]
    split: PathBuf,
    /// Accepted unique grasps per train object.
    #[arg(long)]
    per_object: usize,
    /// Accepted unique grasps per test object (default: --per-object).
    #[arg(long)]
    per_test_object: Option<usize>,
    #[arg(long, default_value_t = defaults().seed)]
    seed: u64,
    /// Output folder (chunks, shadowhand.pt, grasps.json, manifest.json).
    #[arg(long)]
    out: PathBuf,
    /// `i/n`: run only the objects at positions `i, i + n, …` of the split (train then test).
    #[arg(long)]
    shard: Option<String>,
    /// Continue from the chunks already under --out (required when there are any).
    #[arg(long)]
    resume: bool,
    /// Only rebuild the dataset files from the chunks on disk (e.g. after copying shards together).
    #[arg(long)]
    merge_only: bool,
    /// `anneal` (DexGraspNet) or `adam` (with restarts).
    #[arg(long, default_value_t = defaults().optimizer)]
    optimizer: String,
    /// Optimisation steps per attempt.
    #[arg(long, default_value_t = defaults().steps)]
    steps: usize,
    /// Attempts per chunk file.
    #[arg(long, default_value_t = defaults().chunk_size)]
    chunk_size: usize,
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = defaults().threads)]
    threads: usize,
    /// Only these objects (comma-separated `dataset+name`), for pilots.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Leave out split objects whose mesh is missing (recorded in the manifest) instead of failing.
    #[arg(long)]
    skip_missing: bool,
    /// Hand URDF (default: the built-in ShadowHand the evaluator uses).
    #[arg(long)]
    hand: Option<PathBuf>,
    /// SDF and decomposition cache (default: OUT/.cache, git-ignored).
    #[arg(long)]
    cache_dir: Option<PathBuf>,
    /// The engines every physics test of the acceptance runs on, in order (comma-separated or
    /// repeated); a grasp must pass on each (`rapier,mujoco`: both).
    #[arg(long = "engine", value_delimiter = ',', default_values_t = defaults().engines,
          value_parser = crate::choice::parser::<sim::Engine>())]
    engines: Vec<sim::Engine>,
    /// Share of the attempts that start from a neighbour of a grasp the object already kept, once
    /// it has one; 0: every attempt from the initial distribution (as runs made before the search).
    #[arg(long, default_value_t = defaults().neighbour_share)]
    neighbour_share: f64,
    /// No progress bar (log lines instead).
    #[arg(long)]
    no_progress: bool,
}

impl Args {
    fn run(&self) -> DatasetRun {
        DatasetRun {
            objects: self.objects.clone(),
            split: self.split.clone(),
            per_object: self.per_object,
            per_test_object: self.per_test_object,
            seed: self.seed,
            out: self.out.clone(),
            shard: self.shard.clone(),
            resume: self.resume,
            merge_only: self.merge_only,
            optimizer: self.optimizer.clone(),
            steps: self.steps,
            chunk_size: self.chunk_size,
            threads: self.threads,
            only: self.only.clone(),
            skip_missing: self.skip_missing,
            hand: self.hand.clone(),
            cache_dir: self.cache_dir.clone(),
            engines: self.engines.clone(),
            neighbour_share: self.neighbour_share,
        }
    }
}

/// Runs (or resumes) a synthesis job and prints its summary.
pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    for engine in &args.engines {
        engine.check_available()?;
    }
    let progress = if args.no_progress {
        CountBar::lines("grasps")
    } else {
        CountBar::new("grasps")
    };
    let s = run_synth(&args.run(), &progress)?;
    println!(
        "{} grasps on {} objects ({} complete), {:.0} CPU-s",
        s.grasps, s.objects, s.complete_objects, s.cpu_seconds
    );
    let show = |v: Option<f64>, unit: &str| {
        v.map_or_else(|| "n/a".to_string(), |v| format!("{v:.3}{unit}"))
    };
    println!(
        "accepted per CPU-hour {}, CPU-s per grasp {}",
        show(s.accepted_per_cpu_hour, ""),
        show(s.cpu_seconds_per_grasp, "")
    );
    println!(
        "of the attempts: {} pass strict, {} are accepted (clean strict, isaac, every perturbed strict run)",
        show(s.strict_pass_rate, ""),
        show(s.acceptance_rate, "")
    );
    if !s.not_holdable.is_empty() {
        println!(
            "not holdable under strict with margin: {}",
            s.not_holdable.join(", ")
        );
    }
    println!("diversity {}", show(s.diversity_rad, " rad"));
    println!("manifest {}", s.manifest.display());
    Ok(ExitCode::SUCCESS)
}
