//! Entry points of `gagrasp train` and `gagrasp sample`: clap argument structs and functions that
//! return typed results (the binary only prints them).

use crate::checkpoint::{sorted_params, Checkpoint};
use crate::config::{DiffusionConfig, ModelConfig};
use crate::data::{
    cloud_diagonal, load_selection, object_cloud, DataSelection, GraspDataset, SplitPart,
};
use crate::ddpm::SamplingMethod;
use crate::denoiser::GraspDenoiser;
use crate::error::{ModelError, Result};
use crate::guidance::{Guidance, PhysGuidance};
use crate::progress::{ProgressBar, TrainObserver};
use crate::sampler::{
    GuidePoint, Sampler, SamplerOptions, DEFAULT_DDIM_STEPS, DEFAULT_GUIDANCE_CLIP,
};
use crate::schedule::BetaSchedule;
use crate::trainer::{TrainConfig, TrainSummary, Trainer};
use candle_core::{DType, Device, Var};
use gatr::ParamStore;
use hand::io::{GraspFile, MultiDexFile, MultiDexItem};
use hand::HandModel;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Network size presets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelSize {
    /// About 5.0 M parameters ([`ModelConfig::default`]).
    Default,
    /// A small network ([`ModelConfig::small`]).
    Small,
    /// A tiny network for smoke tests ([`ModelConfig::tiny`] on 256 points).
    Tiny,
}

impl ModelSize {
    /// The preset's config.
    pub fn config(self) -> ModelConfig {
        match self {
            ModelSize::Default => ModelConfig::default(),
            ModelSize::Small => ModelConfig::small(),
            ModelSize::Tiny => ModelConfig::tiny(256),
        }
    }
}

/// `--schedule`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ScheduleKind {
    /// Linear betas 1e-4 to 1e-2 (SceneDiffuser's).
    Linear,
    /// The cosine schedule with offset s = 0.008.
    Cosine,
}

impl ScheduleKind {
    /// The betas it names.
    pub fn betas(self) -> BetaSchedule {
        match self {
            ScheduleKind::Linear => DiffusionConfig::default().betas,
            ScheduleKind::Cosine => BetaSchedule::Cosine { s: 0.008 },
        }
    }
    /// The kind of `betas` (a linear schedule of any range counts as linear).
    pub fn of(betas: BetaSchedule) -> Self {
        match betas {
            BetaSchedule::Linear { .. } => ScheduleKind::Linear,
            BetaSchedule::Cosine { .. } => ScheduleKind::Cosine,
        }
    }
}

/// `gagrasp train`.
#[derive(Clone, Debug, clap::Args)]
pub struct TrainArgs {
    /// Directory of grasp JSON files with a `meshes/` directory.
    #[arg(long)]
    pub data: PathBuf,
    /// Output directory (checkpoint, metrics.csv).
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Continue the run checkpointed in --out.
    #[arg(long)]
    pub resume: bool,
    /// Use only the first N grasps.
    #[arg(long)]
    pub max_grasps: Option<usize>,
    /// Use the first FRACTION of each training object's grasps (data-efficiency runs), in (0, 1].
    #[arg(long, default_value_t = 1.0)]
    pub fraction: f64,
    /// Meshes directory (default DATA/meshes).
    #[arg(long)]
    pub meshes: Option<PathBuf>,
    /// Total optimiser updates.
    #[arg(long, default_value_t = 20_000)]
    pub steps: usize,
    #[arg(long, value_enum, default_value_t = ModelSize::Default)]
    pub size: ModelSize,
    /// Add hand keypoints from forward kinematics as grasp tokens.
    #[arg(long)]
    pub keypoints: bool,
    /// Give each keypoint token its nearest object point, offset and distance (needs --keypoints).
    #[arg(long)]
    pub surface: bool,
    /// Noise schedule over T = 100 steps: SceneDiffuser's linear betas 1e-4 to 1e-2 (which
    /// leave alpha_bar_T = 0.60: x_T still holds 77% of the grasp, while sampling starts from pure
    /// noise), or Nichol & Dhariwal's cosine (alpha_bar_T = 0). Cosine is experimental: its
    /// first reverse steps multiply the mean by up to 1 / sqrt(1 - 0.999) = 32, and a small model
    /// after 300 updates sampled non-finite grasps with it (no x0 clipping yet).
    #[arg(long, value_enum, default_value_t = ScheduleKind::Linear)]
    pub schedule: ScheduleKind,
    #[arg(long, default_value_t = 4)]
    pub objects_per_batch: usize,
    #[arg(long, default_value_t = 16)]
    pub grasps_per_object: usize,
    /// Peak learning rate.
    #[arg(long, default_value_t = 3e-4)]
    pub lr: f64,
    #[arg(long, default_value_t = 500)]
    pub checkpoint_every: usize,
}

/// `gagrasp sample`.
#[derive(Clone, Debug, clap::Args)]
pub struct SampleArgs {
    /// A checkpoint directory or a training output directory.
    #[arg(long)]
    pub checkpoint: PathBuf,
    /// The object mesh (STL/OBJ/PLY, metres): the model sees 2048 points sampled from its surface,
    /// and physics guidance uses its signed distance.
    #[arg(long, required_unless_present = "cloud")]
    pub object: Option<PathBuf>,
    /// The object as a point cloud (PLY/NPY/XYZ, metres; e.g. a single depth view) for the model
    /// to see instead of the mesh's samples. Clouds with more than 2048 points are subsampled,
    /// clouds with 256 to 2047 points have points repeated, smaller ones are refused. Guidance
    /// still needs --object.
    #[arg(long)]
    pub cloud: Option<PathBuf>,
    /// Multiply the object's coordinates by S (0.001 for files in millimetres).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    #[arg(long, default_value_t = 64)]
    pub n: usize,
    /// Physics guidance weight lambda (0: none).
    #[arg(long, default_value_t = 0.0)]
    pub guidance: f64,
    /// Guide only the last K denoising steps.
    #[arg(long)]
    pub guidance_last: Option<usize>,
    /// Clip each guidance step (normalised units; 0: no clip): the translation and each rotation
    /// column to norm <= CLIP, each joint to +-CLIP. The raw gradient of L_phys reaches 1e3 and
    /// more where fingers sink into the object; unclipped steps throw samples out of the
    /// network's range, and larger clips trade `isaac` success for `strict` (see
    /// `model::DEFAULT_GUIDANCE_CLIP` for the measurement).
    #[arg(long, default_value_t = DEFAULT_GUIDANCE_CLIP)]
    pub guidance_clip: f64,
    /// Weight a3 of a penetration term added to the guidance loss (0: the paper's L_phys;
    /// `gagrasp refine` uses 0.1). The success test ignores penetration, and the paper's loss
    /// leaves guided samples about 15 mm inside the object.
    #[arg(long, default_value_t = 0.0)]
    pub guidance_penetration: f64,
    /// Sample with DDIM on N quadratically spaced steps of the trained T (8: about 12 times
    /// faster than all T = 100, and as good with the shipped model); 0: the paper's ancestral
    /// sampler on all T.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_DDIM_STEPS)]
    pub ddim: usize,
    /// Where the physics gradient is taken: at the step's mean (the paper) or at the clean
    /// estimate x0_hat.
    #[arg(long, value_enum, default_value_t = GuidePoint::Mean)]
    pub guide_at: GuidePoint,
    /// DDIM's stochasticity eta in [0, 1] (0: deterministic given x_T; ignored with --ddim 0).
    /// With the shipped model and eta 1, 10 steps give 75.0% isaac success, 8 steps 76.2%, 6
    /// steps 72.5% (ancestral on all 100: 68.8%; docs/results/ddim*).
    #[arg(long, default_value_t = 1.0)]
    pub eta: f64,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory (grasps.json, grasps.pt).
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 64)]
    pub batch: usize,
}

/// What `train` did.
#[derive(Clone, Debug)]
pub struct TrainOutcome {
    pub summary: TrainSummary,
    pub parameters: usize,
    pub grasps: usize,
    pub objects: usize,
}

/// What `sample` wrote.
#[derive(Clone, Debug)]
pub struct SampleOutcome {
    pub grasps: Vec<Vec<f64>>,
    pub json: PathBuf,
    pub pt: PathBuf,
    /// What the user should know about the result (an object outside the training sizes).
    pub warnings: Vec<String>,
}

fn shadowhand() -> Result<Arc<HandModel>> {
    Ok(Arc::new(HandModel::shadowhand()?))
}

/// `gagrasp train` with a progress bar.
pub fn run_train(args: &TrainArgs) -> Result<TrainOutcome> {
    run_train_with(args, &mut ProgressBar::default())
}

/// `gagrasp train` reporting to `observer`.
pub fn run_train_with(args: &TrainArgs, observer: &mut dyn TrainObserver) -> Result<TrainOutcome> {
    let mut trainer = trainer(args)?;
    let parameters = trainer.parameter_count();
    let summary = trainer.run(&args.out, observer)?;
    let (grasps, objects) = trainer_data_size(&trainer);
    Ok(TrainOutcome {
        summary,
        parameters,
        grasps,
        objects,
    })
}

/// The trainer `gagrasp train` runs: resumed from the checkpoint in `args.out` with `--resume`,
/// new otherwise (refusing a directory that already holds a checkpoint).
pub fn trainer(args: &TrainArgs) -> Result<Trainer> {
    gatr::threads::single_candle_pool();
    let hand = shadowhand()?;
    let selection = DataSelection {
        part: SplitPart::Train,
        fraction: args.fraction,
        max_grasps: args.max_grasps,
    };
    let load = |cloud_points: usize, seed: u64| {
        load_selection(
            &args.data,
            args.meshes.as_deref(),
            &hand,
            cloud_points,
            seed,
            &selection,
        )
    };
    if args.resume {
        let ckpt = Checkpoint::open(&args.out)?;
        if ckpt.meta.train.seed != args.seed {
            return Err(ModelError::config(
                "--seed",
                format!(
                    "{} differs from the checkpoint's {}; resume with the same seed",
                    args.seed, ckpt.meta.train.seed
                ),
            ));
        }
        let raw = load(ckpt.meta.model.cloud_points, args.seed)?;
        let dataset = GraspDataset::new(&raw, ckpt.meta.normaliser.clone())?;
        Trainer::resume(&ckpt, dataset, hand.clone(), Some(args.steps))
    } else {
        if Checkpoint::open(&args.out).is_ok() {
            return Err(ModelError::config(
                "--out",
                format!(
                    "{} already holds a checkpoint; pass --resume or another directory",
                    args.out.display()
                ),
            ));
        }
        let mut cfg = args.size.config();
        cfg.keypoints = args.keypoints;
        cfg.surface = args.surface;
        cfg.diffusion.betas = args.schedule.betas();
        let raw = load(cfg.cloud_points, args.seed)?;
        let norm = GraspDataset::fit_normaliser(&raw, hand.limits())?;
        let dataset = GraspDataset::new(&raw, norm)?;
        let mut tc = TrainConfig::new(args.seed, args.steps);
        tc.objects_per_batch = args.objects_per_batch;
        tc.grasps_per_object = args.grasps_per_object;
        tc.lr.peak = args.lr;
        tc.checkpoint_every = args.checkpoint_every;
        Trainer::new(&cfg, tc, dataset, hand.clone())
    }
}

fn trainer_data_size(t: &Trainer) -> (usize, usize) {
    let d = t.dataset();
    (d.len(), d.objects.len())
}

/// Loads a checkpoint's EMA network for sampling.
pub fn load_denoiser(ckpt: &Checkpoint, hand: Arc<HandModel>) -> Result<GraspDenoiser> {
    let (model, params) = checkpoint_network(ckpt, hand)?;
    ckpt.load_model(&params, DType::F32)?;
    Ok(model)
}

/// The network of a checkpoint's config for `hand` (checked against the checkpoint's joints) and
/// its parameters, sorted by name, still at their initial values.
pub fn checkpoint_network(
    ckpt: &Checkpoint,
    hand: Arc<HandModel>,
) -> Result<(GraspDenoiser, Vec<(String, Var)>)> {
    let names: Vec<String> = hand.joint_names().iter().map(|s| s.to_string()).collect();
    if names != ckpt.meta.joint_names {
        return Err(ModelError::checkpoint(
            &ckpt.dir,
            format!(
                "trained for joints {:?}, the hand has {names:?}",
                ckpt.meta.joint_names
            ),
        ));
    }
    let store = ParamStore::new(0);
    let model = GraspDenoiser::new(
        store.var_builder(DType::F32, &Device::Cpu),
        &ckpt.meta.model,
        &ckpt.meta.normaliser,
        Some(hand),
    )?;
    Ok((model, sorted_params(store.var_map())?))
}

/// `gagrasp sample`.
pub fn run_sample(args: &SampleArgs) -> Result<SampleOutcome> {
    gatr::threads::single_candle_pool();
    if !(args.scale > 0.0 && args.scale.is_finite()) {
        return Err(ModelError::config(
            "--scale",
            format!("{} is not a positive factor", args.scale),
        ));
    }
    let hand = shadowhand()?;
    let ckpt = Checkpoint::open(&args.checkpoint)?;
    let model = load_denoiser(&ckpt, hand.clone())?;
    let mesh = args
        .object
        .as_deref()
        .map(|p| load_scaled_mesh(p, args.scale))
        .transpose()?;
    let source = args.cloud.as_deref().or(args.object.as_deref());
    let name = source.map_or_else(|| "object".into(), object_name);
    let points = ckpt.meta.model.cloud_points;
    let cloud = match (&args.cloud, &mesh) {
        (Some(path), _) => {
            let raw = geom::load_point_cloud(path)?;
            let raw = if args.scale == 1.0 {
                raw
            } else {
                raw.scaled(args.scale)?
            };
            raw.resample(points, args.seed)?
        }
        (None, Some(m)) => object_cloud(m, &name, points, args.seed),
        (None, None) => {
            return Err(ModelError::config(
                "--object",
                "pass --object MESH or --cloud FILE",
            ))
        }
    };
    if args.guidance > 0.0 && mesh.is_none() {
        return Err(ModelError::config(
            "--guidance",
            "physics guidance needs the object's surface: pass --object MESH as well",
        ));
    }
    let phys = guidance_loss(args.guidance_penetration)?;
    let opts = SamplerOptions {
        n: args.n,
        seed: args.seed,
        guidance: args.guidance,
        guidance_last: args.guidance_last,
        guidance_clip: (args.guidance_clip > 0.0).then_some(args.guidance_clip),
        batch: args.batch,
        method: match args.ddim {
            0 => SamplingMethod::Ancestral,
            steps => SamplingMethod::Ddim {
                steps,
                eta: args.eta,
            },
        },
        guide_at: args.guide_at,
    };
    let warnings: Vec<String> = ckpt
        .meta
        .size_warning(cloud_diagonal(cloud.iter().copied()))
        .into_iter()
        .collect();
    let grasps = sample_for_cloud(&model, &ckpt, &hand, &cloud, mesh.as_ref(), &opts, &phys)?;
    Ok(SampleOutcome {
        warnings,
        ..write_grasps(&args.out, &hand, &name, &grasps)?
    })
}

/// Loads a mesh whose units are `scale` metres (1 for metres, 0.001 for millimetres): the
/// extent check that catches millimetre files applies after scaling.
pub fn load_scaled_mesh(path: &Path, scale: f64) -> Result<geom::Mesh> {
    if scale == 1.0 {
        return Ok(geom::load_mesh(path)?);
    }
    let unchecked = geom::MeshValidation {
        max_extent: f64::INFINITY,
        ..geom::MeshValidation::default()
    };
    let raw = geom::load_mesh_with(path, &unchecked)?;
    Ok(geom::Mesh::with_validation(
        raw.name().to_string(),
        raw.vertices()
            .iter()
            .map(|&v| geom::vec3::scale(v, scale))
            .collect(),
        raw.triangles().to_vec(),
        &geom::MeshValidation::default(),
    )?)
}

/// The physics loss that guides sampling: the paper's L_phys (`diffphys::PhysConfig::default`)
/// plus `penetration_weight` times this project's penetration term (`--guidance-penetration`,
/// refused unless finite and >= 0).
pub fn guidance_loss(penetration_weight: f64) -> Result<diffphys::PhysConfig> {
    if !(penetration_weight.is_finite() && penetration_weight >= 0.0) {
        return Err(ModelError::config(
            "--guidance-penetration",
            format!("{penetration_weight} is not a weight >= 0"),
        ));
    }
    Ok(diffphys::PhysConfig {
        penetration_weight,
        ..diffphys::PhysConfig::default()
    })
}

/// Grasps for `mesh` (object frame, metres): the model sees 2048 surface samples (seeded by
/// `opts.seed`), and with `opts.guidance > 0` the mesh's physics loss `phys` guides sampling.
pub fn sample_for_mesh(
    model: &GraspDenoiser,
    ckpt: &Checkpoint,
    hand: &Arc<HandModel>,
    (mesh, name): (&geom::Mesh, &str),
    opts: &SamplerOptions,
    phys: &diffphys::PhysConfig,
) -> Result<Vec<Vec<f64>>> {
    let cloud = object_cloud(mesh, name, ckpt.meta.model.cloud_points, opts.seed);
    sample_for_cloud(model, ckpt, hand, &cloud, Some(mesh), opts, phys)
}

/// Grasps for an object the model sees as `cloud` (object frame, metres, the checkpoint's point
/// count). With `opts.guidance > 0`, the loss `phys` of `mesh` guides the last steps:
/// mu_hat = mu - lambda grad L_phys (`diffphys::PhysLoss`, paper section 4.3; descent, where the
/// paper prints +).
pub fn sample_for_cloud(
    model: &GraspDenoiser,
    ckpt: &Checkpoint,
    hand: &Arc<HandModel>,
    cloud: &[[f64; 3]],
    mesh: Option<&geom::Mesh>,
    opts: &SamplerOptions,
    phys: &diffphys::PhysConfig,
) -> Result<Vec<Vec<f64>>> {
    let sampler = Sampler::new(model, &ckpt.meta.normaliser)?;
    match mesh {
        Some(mesh) if opts.guidance > 0.0 => {
            let field = diffphys::ObjectField::from_mesh(mesh, &diffphys::FieldOptions::default())
                .map_err(|e| ModelError::Guidance(e.to_string()))?;
            let loss = diffphys::PhysLoss::new(&field, hand, *phys)
                .map_err(|e| ModelError::Guidance(e.to_string()))?;
            let guidance = PhysGuidance::new(loss)?;
            sampler.sample(cloud, opts, Some(&guidance as &dyn Guidance))
        }
        _ => sampler.sample(cloud, opts, None),
    }
}

/// The object name of a mesh path (its file stem).
pub fn object_name(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "object".into(), |s| s.to_string_lossy().into_owned())
}

/// Writes `grasps.json` (the project's grasp file) and `grasps.pt` (MultiDex layout) into `out`.
pub fn write_grasps(
    out: &Path,
    hand: &HandModel,
    object: &str,
    grasps: &[Vec<f64>],
) -> Result<SampleOutcome> {
    std::fs::create_dir_all(out).map_err(|e| ModelError::io(out, "cannot create", e))?;
    let json = out.join("grasps.json");
    GraspFile::new(
        hand,
        grasps.to_vec(),
        vec![object.to_string(); grasps.len()],
    )
    .write(&json)?;
    let pt = out.join("grasps.pt");
    let items = grasps
        .iter()
        .map(|g| MultiDexItem {
            q: g.clone(),
            object: object.to_string(),
            robot: hand.name().to_string(),
            object_rotation: None,
        })
        .collect();
    MultiDexFile::new(hand.name(), items).write(&pt)?;
    Ok(SampleOutcome {
        grasps: grasps.to_vec(),
        json,
        pt,
        warnings: Vec::new(),
    })
}
