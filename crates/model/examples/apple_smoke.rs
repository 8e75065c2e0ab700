//! Smoke training run on the 1,664 GenDexGrasp apple grasps (real data): converts them to the
//! project's grasp JSON, trains through `model::cli::run_train_with`, prints the loss curve and
//! s/step, then samples a few grasps from the checkpoint.
//!
//! `cargo run --release -p model --example apple_smoke -- --steps 200 --size small --out /tmp/apple`

#[global_allocator]
static A: mimalloc::MiMalloc = mimalloc::MiMalloc;

use clap::Parser;
use model::cli::{run_sample, run_train_with, ModelSize, SampleArgs, TrainArgs};
use model::progress::TrainObserver;
use model::trainer::StepReport;
use std::path::{Path, PathBuf};

#[derive(Parser)]
struct Args {
    #[arg(long, default_value_t = 200)]
    steps: usize,
    #[arg(long, value_enum, default_value_t = ModelSize::Small)]
    size: ModelSize,
    #[arg(long, default_value_t = 32)]
    grasps_per_object: usize,
    #[arg(long)]
    keypoints: bool,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[arg(long)]
    resume: bool,
    #[arg(long)]
    out: PathBuf,
    /// Grasps to sample after training (0: none).
    #[arg(long, default_value_t = 8)]
    sample: usize,
    /// Physics guidance weight for the samples.
    #[arg(long, default_value_t = 0.0)]
    guidance: f64,
    /// Guide only the last K steps.
    #[arg(long)]
    guidance_last: Option<usize>,
}

/// Prints every 10th update.
struct Printer;

impl TrainObserver for Printer {
    fn start(&mut self, first: usize, total: usize) {
        println!("training updates {first}..{total}");
    }
    fn step(&mut self, r: &StepReport) {
        if r.step.is_multiple_of(10) || r.step <= 3 {
            println!(
                "step {:5} loss {:.4} lr {:.2e} |g| {:.3} {:.2} s",
                r.step, r.loss, r.lr, r.grad_norm, r.seconds
            );
        }
    }
    fn checkpoint(&mut self, step: usize, dir: &Path) {
        println!("checkpoint at {step}: {}", dir.display());
    }
    fn finish(&mut self) {}
}

fn write_data(dir: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let shared = geom::shared_data_dir().ok_or("no shared data directory")?;
    let npy = shared.join("reference/gendexgrasp_apple_grasps/apple_final_q.npy");
    let hand::io::NpyArray::Numeric { shape, data } = hand::io::read_npy(&npy)? else {
        return Err("apple_final_q.npy is not numeric".into());
    };
    let d = *shape.last().ok_or("empty shape")?;
    let grasps: Vec<Vec<f64>> = data.chunks_exact(d).map(<[f64]>::to_vec).collect();
    let hand = hand::HandModel::shadowhand()?;
    let objects = vec!["contactdb+apple".to_string(); grasps.len()];
    std::fs::create_dir_all(dir)?;
    hand::io::GraspFile::new(&hand, grasps, objects).write(dir.join("apple.json"))?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let data = args.out.join("data");
    write_data(&data)?;
    let meshes = geom::shared_data_dir()
        .ok_or("no shared data directory")?
        .join("multidex/objects");
    let train = TrainArgs {
        data: data.clone(),
        out: args.out.join("run"),
        seed: args.seed,
        resume: args.resume,
        max_grasps: None,
        fraction: 1.0,
        meshes: Some(meshes.clone()),
        steps: args.steps,
        size: args.size,
        keypoints: args.keypoints,
        surface: false,
        schedule: model::cli::ScheduleKind::Linear,
        objects_per_batch: 1,
        grasps_per_object: args.grasps_per_object,
        lr: 3e-4,
        checkpoint_every: 100,
    };
    let out = run_train_with(&train, &mut Printer)?;
    let l = &out.summary.losses;
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len().max(1) as f64;
    let k = (l.len() / 10).max(1);
    println!(
        "parameters {} | grasps {} on {} object(s) | {:.3} s/step | loss first {k}: {:.4}, last {k}: {:.4}",
        out.parameters,
        out.grasps,
        out.objects,
        out.summary.seconds_per_step,
        mean(&l[..k.min(l.len())]),
        mean(&l[l.len().saturating_sub(k)..])
    );
    if args.sample > 0 {
        let start = std::time::Instant::now();
        let s = run_sample(&SampleArgs {
            checkpoint: args.out.join("run"),
            object: Some(meshes.join("contactdb/apple/apple.stl")),
            cloud: None,
            scale: 1.0,
            n: args.sample,
            guidance: args.guidance,
            guidance_last: args.guidance_last,
            guidance_clip: 0.1,
            guidance_penetration: 0.0,
            ddim: 0,
            guide_at: model::GuidePoint::Mean,
            eta: 0.0,
            seed: 1,
            out: args.out.join("samples"),
            batch: 64,
        })?;
        println!(
            "sampled {} grasps in {:.1} s -> {}",
            s.grasps.len(),
            start.elapsed().as_secs_f64(),
            s.json.display()
        );
    }
    Ok(())
}
