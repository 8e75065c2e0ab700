//! `gagrasp train` and `gagrasp sample`: the GAGrasp diffusion model.

use crate::choice;
use crate::progress::TrainBar;
use crate::sampling::SamplingFlags;
use model::pipeline::{run_sample, run_train, SampleJob, TrainJob};
use model::{ModelSize, ScheduleKind};
use std::path::PathBuf;
use std::process::ExitCode;

/// The defaults of `gagrasp train`, owned by [`TrainJob::new`].
fn train_defaults() -> TrainJob {
    TrainJob::new("", "")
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
    #[arg(long, default_value_t = train_defaults().seed)]
    seed: u64,
    /// Continue the run checkpointed in --out.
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
    /// Total optimiser updates.
    #[arg(long, default_value_t = train_defaults().steps)]
    steps: usize,
    #[arg(long, value_parser = choice::parser::<ModelSize>(), default_value = train_defaults().size.name())]
    size: ModelSize,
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
    /// yet).
    #[arg(long, value_parser = choice::parser::<ScheduleKind>(), default_value = train_defaults().schedule.name())]
    schedule: ScheduleKind,
    #[arg(long, default_value_t = train_defaults().objects_per_batch)]
    objects_per_batch: usize,
    #[arg(long, default_value_t = train_defaults().grasps_per_object)]
    grasps_per_object: usize,
    /// Peak learning rate.
    #[arg(long, default_value_t = train_defaults().lr)]
    lr: f64,
    #[arg(long, default_value_t = train_defaults().checkpoint_every)]
    checkpoint_every: usize,
}

impl TrainArgs {
    fn job(&self) -> TrainJob {
        TrainJob {
            data: self.data.clone(),
            out: self.out.clone(),
            seed: self.seed,
            resume: self.resume,
            max_grasps: self.max_grasps,
            fraction: self.fraction,
            meshes: self.meshes.clone(),
            steps: self.steps,
            size: self.size,
            keypoints: self.keypoints,
            surface: self.surface,
            schedule: self.schedule,
            objects_per_batch: self.objects_per_batch,
            grasps_per_object: self.grasps_per_object,
            lr: self.lr,
            checkpoint_every: self.checkpoint_every,
        }
    }
}

/// `gagrasp sample`.
#[derive(Clone, Debug, clap::Args)]
pub struct SampleArgs {
    /// A checkpoint directory or a training output directory.
    #[arg(long)]
    checkpoint: PathBuf,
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
    #[arg(long, default_value_t = 1.0)]
    scale: f64,
    #[command(flatten)]
    sampling: SamplingFlags,
    /// Output directory (grasps.json, grasps.pt).
    #[arg(long)]
    out: PathBuf,
}

impl SampleArgs {
    fn job(&self) -> anyhow::Result<SampleJob> {
        Ok(SampleJob {
            checkpoint: self.checkpoint.clone(),
            object: self.object.clone(),
            cloud: self.cloud.clone(),
            scale: self.scale,
            options: self.sampling.options()?,
            out: self.out.clone(),
        })
    }
}

/// Trains (or resumes) a model and prints what it did.
pub fn train(args: &TrainArgs) -> anyhow::Result<ExitCode> {
    let outcome = run_train(&args.job(), &mut TrainBar::default())?;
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
    let outcome = run_sample(&args.job()?)?;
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
