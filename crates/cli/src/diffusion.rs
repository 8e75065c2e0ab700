//! `gagrasp train` and `gagrasp sample`: the GAGrasp diffusion model.

use crate::choice;
use crate::progress::{CountBar, TrainBar};
use crate::sampling::{PolishFlags, SamplingFlags};
use model::pipeline::{run_sample, run_train, SampleJob, TrainJob};
use model::{ModelSize, ScheduleKind};
use std::path::PathBuf;
use std::process::ExitCode;

/// The defaults of `gagrasp train`, owned by [`TrainJob::new`].
fn train_defaults() -> TrainJob {
    TrainJob::new("", "")
}

/// The help of a setting that a new run takes from `default` and a resumed run from its checkpoint.
fn new_or_resumed(what: &str, default: impl std::fmt::Display) -> String {
    format!("{what} [new runs: {default}; a resumed run keeps its own, and refuses another]")
}

/// `gagrasp train`.
#[derive(Clone, Debug, clap::Args)]
pub struct TrainArgs {
    /// Directory of grasp JSON files with a `meshes/` directory.
    #[arg(long)]
    data: PathBuf,
    /// Output directory (checkpoint, metrics.csv).
    #[arg(long)]
    out: PathBuf,
    #[arg(long, help = new_or_resumed("Random seed", train_defaults().seed))]
    seed: Option<u64>,
    /// Continue the run checkpointed in --out (its settings are the defaults; a flag that
    /// contradicts them is refused).
    #[arg(long)]
    resume: bool,
    /// Use only the first N grasps.
    #[arg(long)]
    max_grasps: Option<usize>,
    /// Use the first FRACTION of each training object's grasps (data-efficiency runs), in (0, 1].
    #[arg(long, default_value_t = train_defaults().fraction)]
    fraction: f64,
    /// Meshes directory (default DATA/meshes).
    #[arg(long)]
    meshes: Option<PathBuf>,
    #[arg(long, help = new_or_resumed("Total optimiser updates", train_defaults().steps))]
    steps: Option<usize>,
    #[arg(long, value_parser = choice::parser::<ModelSize>(), help = new_or_resumed("Network size", train_defaults().size.name()))]
    size: Option<ModelSize>,
    /// Add hand keypoints from forward kinematics as grasp tokens.
    #[arg(long)]
    keypoints: bool,
    /// Give each keypoint token its nearest object point, offset and distance (needs --keypoints).
    #[arg(long)]
    surface: bool,
    /// Noise schedule over T = 100 steps: SceneDiffuser's linear betas 1e-4 to 1e-2 (which
    /// leave alpha_bar_T = 0.60: x_T still holds 77% of the grasp, while sampling starts from pure
    /// noise), or Nichol & Dhariwal's cosine (alpha_bar_T = 0). Cosine is experimental: its
    /// first reverse steps multiply the mean by up to 1 / sqrt(1 - 0.999) = 32 (no x0 clipping
    /// yet). New runs: linear; a resumed run keeps its own.
    #[arg(long, value_parser = choice::parser::<ScheduleKind>())]
    schedule: Option<ScheduleKind>,
    #[arg(long, help = new_or_resumed("Objects per batch", train_defaults().objects_per_batch))]
    objects_per_batch: Option<usize>,
    #[arg(long, help = new_or_resumed("Grasps per object in a batch", train_defaults().grasps_per_object))]
    grasps_per_object: Option<usize>,
    #[arg(long, help = new_or_resumed("Peak learning rate", train_defaults().lr))]
    lr: Option<f64>,
    #[arg(long, help = new_or_resumed("Updates between checkpoints (0: only at the end)", train_defaults().checkpoint_every))]
    checkpoint_every: Option<usize>,
    /// Add the loss on the predicted clean grasp with weight LAMBDA: the synthesis energy
    /// (contact distance, penetration, self-penetration, joint limits) of x0_hat through the
    /// hand's kinematics, weighted by alpha_bar_t. New runs: off; a resumed run keeps its own.
    #[arg(long, value_name = "LAMBDA")]
    clean_loss: Option<f64>,
}

impl TrainArgs {
    /// The job: a new run's defaults, or with --resume the checkpointed run's settings, with the
    /// flags given on top.
    fn job(&self) -> anyhow::Result<TrainJob> {
        let base = if self.resume {
            TrainJob::resuming(&self.data, &self.out)?
        } else {
            TrainJob::new(&self.data, &self.out)
        };
        Ok(TrainJob {
            seed: self.seed.unwrap_or(base.seed),
            max_grasps: self.max_grasps,
            fraction: self.fraction,
            meshes: self.meshes.clone(),
            steps: self.steps.unwrap_or(base.steps),
            size: self.size.unwrap_or(base.size),
            keypoints: self.keypoints || base.keypoints,
            surface: self.surface || base.surface,
            schedule: self.schedule.unwrap_or(base.schedule),
            objects_per_batch: self.objects_per_batch.unwrap_or(base.objects_per_batch),
            grasps_per_object: self.grasps_per_object.unwrap_or(base.grasps_per_object),
            lr: self.lr.unwrap_or(base.lr),
            checkpoint_every: self.checkpoint_every.unwrap_or(base.checkpoint_every),
            clean_loss: self.clean_loss.or(base.clean_loss),
            ..base
        })
    }
}

/// `gagrasp sample`.
#[derive(Clone, Debug, clap::Args)]
pub struct SampleArgs {
    /// A checkpoint directory or a training output directory (default: the shipped model).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// The object mesh (STL/OBJ/PLY, metres): the model sees 2048 points sampled from its surface,
    /// and physics guidance uses its signed distance.
    #[arg(long, required_unless_present = "cloud")]
    object: Option<PathBuf>,
    /// The object as a point cloud (PLY/NPY/XYZ, metres; e.g. a single depth view) for the model
    /// to see instead of the mesh's samples. Clouds with more than 2048 points are subsampled,
    /// clouds with 256 to 2047 points have points repeated, smaller ones are refused. Guidance
    /// still needs --object.
    #[arg(long)]
    cloud: Option<PathBuf>,
    /// Multiply the object's coordinates by S (0.001 for files in millimetres).
    #[arg(long, default_value_t = model::pipeline::DEFAULT_SCALE)]
    scale: f64,
    #[command(flatten)]
    sampling: SamplingFlags,
    #[command(flatten)]
    polish: PolishFlags,
    /// Output directory (grasps.json, grasps.pt).
    #[arg(long)]
    out: PathBuf,
}

impl SampleArgs {
    fn job(&self) -> anyhow::Result<SampleJob> {
        let checkpoint = match &self.checkpoint {
            Some(c) => c.clone(),
            None => crate::shipped::checkpoint()?,
        };
        Ok(SampleJob {
            checkpoint,
            object: self.object.clone(),
            cloud: self.cloud.clone(),
            scale: self.scale,
            options: self.sampling.options()?,
            polish: self.polish.polish()?,
            out: self.out.clone(),
        })
    }
}

/// Trains (or resumes) a model and prints what it did.
pub fn train(args: &TrainArgs) -> anyhow::Result<ExitCode> {
    let outcome = run_train(&args.job()?, &mut TrainBar::default())?;
    for w in &outcome.warnings {
        eprintln!("warning: {w}");
    }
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
pub fn sample(args: &SampleArgs) -> anyhow::Result<ExitCode> {
    let outcome = run_sample(&args.job()?, &CountBar::transient("grasps"))?;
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
