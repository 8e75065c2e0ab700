//! Trains one baseline on a dataset directory (the `data/synth` layout, read with
//! `model::data::load_selection`: its train split), writes a checkpoint, and measures training
//! throughput (grasps/s) and the latency of sampling 64 grasps for one training object.
//!
//! ```sh
//! MIMALLOC_PURGE_DELAY=-1 cargo run --release -p gagrasp --example train_baseline -- \
//!     --data data/synth --meshes ../shared/data/multidex/objects \
//!     --model scenediffuser-matched --steps 20 --seed 0 --out /tmp/sd-matched
//! ```
//!
//! `--model` is one of `scenediffuser`, `scenediffuser-matched`, `ffhnet`, `ffhnet-canonical`,
//! `scenediffuser-tiny`, `ffhnet-tiny`.

#[global_allocator]
static A: mimalloc::MiMalloc = mimalloc::MiMalloc;

use baselines::{BaselineTrainer, GraspGenerator, Preset};
use clap::Parser;
use model::data::{load_selection, DataSelection, SplitPart};
use model::progress::Silent;
use model::{GraspDataset, TrainConfig};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Parser)]
struct Args {
    /// Dataset directory (grasps.json + manifest.json, or grasp JSON files).
    #[arg(long)]
    data: PathBuf,
    /// Meshes directory (default DATA/meshes, else the shared MultiDex objects).
    #[arg(long)]
    meshes: Option<PathBuf>,
    /// Baseline preset.
    #[arg(long)]
    model: String,
    #[arg(long, default_value_t = 100)]
    steps: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[arg(long)]
    out: PathBuf,
    /// Use the first FRACTION of each training object's grasps, in (0, 1].
    #[arg(long, default_value_t = 1.0)]
    fraction: f64,
    #[arg(long)]
    max_grasps: Option<usize>,
    #[arg(long, default_value_t = 4)]
    objects_per_batch: usize,
    #[arg(long, default_value_t = 16)]
    grasps_per_object: usize,
    /// Peak learning rate.
    #[arg(long, default_value_t = 3e-4)]
    lr: f64,
    /// Grasps sampled for the latency figure (0: none).
    #[arg(long, default_value_t = 64)]
    sample: usize,
    /// Latency repetitions (the median is reported).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    gatr::threads::single_candle_pool();
    let args = Args::parse();
    let preset: Preset = args.model.parse()?;
    let arch = preset.config();
    let hand = hand::HandModel::shadowhand()?;
    let selection = DataSelection {
        part: SplitPart::Train,
        fraction: args.fraction,
        max_grasps: args.max_grasps,
    };
    let raw = load_selection(
        &args.data,
        args.meshes.as_deref(),
        &hand,
        arch.cloud_points(),
        args.seed,
        &selection,
    )?;
    let norm = GraspDataset::fit_normaliser(&raw, hand.limits())?;
    let dataset = GraspDataset::new(&raw, norm)?;
    println!(
        "{}: {} grasps of {} objects, length scale {:.4} m",
        preset.name(),
        dataset.len(),
        dataset.objects.len(),
        dataset.normaliser.length_scale
    );
    let mut cfg = TrainConfig::new(args.seed, args.steps);
    cfg.objects_per_batch = args.objects_per_batch;
    cfg.grasps_per_object = args.grasps_per_object;
    cfg.lr.peak = args.lr;
    let batch = cfg.objects_per_batch.min(dataset.objects.len()) * cfg.grasps_per_object;
    let mut trainer = BaselineTrainer::new(preset.name(), &arch, cfg, dataset, &hand)?;
    println!("parameters: {}", trainer.parameter_count());
    let summary = trainer.run(&args.out, &mut Silent)?;
    let tail = &summary.losses[summary.losses.len().saturating_sub(10)..];
    println!(
        "loss: first {:.4}, mean of the last {} {:.4}",
        summary.losses.first().copied().unwrap_or(f64::NAN),
        tail.len(),
        tail.iter().sum::<f64>() / tail.len().max(1) as f64
    );
    println!(
        "training: {:.3} s/step, {:.1} grasps/s (batch {batch}), checkpoint {}",
        summary.seconds_per_step,
        batch as f64 / summary.seconds_per_step,
        summary.checkpoint.display()
    );
    if args.sample > 0 {
        let model = trainer.into_generator()?;
        let object = &raw[0];
        let times: Vec<f64> = (0..args.repeats.max(1))
            .map(|k| {
                let start = Instant::now();
                model.sample(&object.cloud, args.sample, k as u64)?;
                Ok(start.elapsed().as_secs_f64())
            })
            .collect::<baselines::Result<_>>()?;
        println!(
            "sampling {} grasps for {}: median {:.3} s over {} runs",
            args.sample,
            object.name,
            median(times),
            args.repeats.max(1)
        );
    }
    Ok(())
}
