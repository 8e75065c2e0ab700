//! The train and sample pipelines behind `gagrasp train` and `gagrasp sample`: plain job structs
//! in, typed results out (the binary parses the command line and prints).

use crate::checkpoint::{sorted_params, Checkpoint};
use crate::clean_loss::{CleanGraspLoss, CleanLossConfig};
use crate::config::{ModelConfig, ModelSize, ScheduleKind};
use crate::data::{
    cloud_diagonal, find_mesh, load_selection, meshes_dir, object_cloud, DataSelection,
    GraspDataset, SplitPart,
};
use crate::denoiser::GraspDenoiser;
use crate::error::{ModelError, Result};
use crate::guidance::{Guidance, PhysGuidance};
use crate::progress::{SampleProgress, TrainObserver};
use crate::sampler::{Sampler, SamplerOptions};
use crate::trainer::{TrainConfig, TrainSummary, Trainer};
use candle_core::{DType, Device, Var};
use gatr::ParamStore;
use hand::io::{multidex_file, GraspFile};
use hand::GraspSet;
use hand::HandModel;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A training run (`gagrasp train`).
#[derive(Clone, Debug, PartialEq)]
pub struct TrainJob {
    /// Directory of grasp JSON files with a `meshes/` directory.
    pub data: PathBuf,
    /// Output directory (checkpoint, metrics.csv).
    pub out: PathBuf,
    pub seed: u64,
    /// Continue the run checkpointed in `out`.
    pub resume: bool,
    /// Use only the first N grasps.
    pub max_grasps: Option<usize>,
    /// Use the first `fraction` of each training object's grasps, in (0, 1].
    pub fraction: f64,
    /// Meshes directory (default `data/meshes`).
    pub meshes: Option<PathBuf>,
    /// Total optimiser updates.
    pub steps: usize,
    pub size: ModelSize,
    /// Add hand keypoints from forward kinematics as grasp tokens.
    pub keypoints: bool,
    /// Give each keypoint token its nearest object point, offset and distance (needs `keypoints`).
    pub surface: bool,
    /// The noise schedule over T = 100 steps.
    pub schedule: ScheduleKind,
    pub objects_per_batch: usize,
    pub grasps_per_object: usize,
    /// Peak learning rate.
    pub lr: f64,
    pub checkpoint_every: usize,
    /// The weight `lambda` of the loss on the predicted clean grasp ([`crate::clean_loss`]);
    /// `None`: the epsilon objective alone.
    pub clean_loss: Option<f64>,
}

impl TrainJob {
    /// A new run on `data` into `out` with the defaults: seed 0, all the data, 20 000 updates of
    /// the default network on the linear schedule, and [`TrainConfig::new`]'s batch, learning
    /// rate and checkpoint interval.
    pub fn new(data: impl Into<PathBuf>, out: impl Into<PathBuf>) -> Self {
        let steps = 20_000;
        let train = TrainConfig::new(0, steps);
        TrainJob {
            data: data.into(),
            out: out.into(),
            seed: train.seed,
            resume: false,
            max_grasps: None,
            fraction: 1.0,
            meshes: None,
            steps,
            size: ModelSize::Default,
            keypoints: false,
            surface: false,
            schedule: ScheduleKind::Linear,
            objects_per_batch: train.objects_per_batch,
            grasps_per_object: train.grasps_per_object,
            lr: train.lr.peak,
            checkpoint_every: train.checkpoint_every,
            clean_loss: train.clean_loss.map(|c| c.weight),
        }
    }

    /// The run checkpointed in `out`, to be resumed on `data`: every setting as that run was
    /// trained with (its seed, network, schedule, batch, learning rate, checkpoint interval and
    /// update count).
    pub fn resuming(data: impl Into<PathBuf>, out: impl Into<PathBuf>) -> Result<Self> {
        let out = out.into();
        let ckpt = Checkpoint::open(&out)?;
        let (model, train) = (&ckpt.meta.model, &ckpt.meta.train);
        let size = ModelSize::of(model).ok_or_else(|| {
            ModelError::checkpoint(&ckpt.dir, "its network is none of the size presets")
        })?;
        Ok(TrainJob {
            seed: train.seed,
            resume: true,
            steps: train.steps,
            size,
            keypoints: model.keypoints,
            surface: model.surface,
            schedule: ScheduleKind::of(model.diffusion.betas),
            objects_per_batch: train.objects_per_batch,
            grasps_per_object: train.grasps_per_object,
            lr: train.lr.peak,
            checkpoint_every: train.checkpoint_every,
            clean_loss: train.clean_loss.map(|c| c.weight),
            ..TrainJob::new(data, out)
        })
    }

    /// The network this job trains.
    fn model_config(&self) -> ModelConfig {
        let mut cfg = self.size.config();
        cfg.keypoints = self.keypoints;
        cfg.surface = self.surface;
        cfg.diffusion.betas = self.schedule.betas();
        cfg
    }

    /// Refuses to resume `ckpt` with settings other than those it was trained with (a changed
    /// network, batch or learning rate would silently be ignored), or with fewer updates than it
    /// has done.
    fn check_resume(&self, ckpt: &Checkpoint) -> Result<()> {
        let (model, train) = (&ckpt.meta.model, &ckpt.meta.train);
        let differs = |flag: &'static str, asked: String, trained: String| {
            ModelError::config(
                flag,
                format!("{asked} differs from the checkpoint's {trained}; resume with the run's own settings"),
            )
        };
        let asked = self.model_config();
        let trained_schedule = ScheduleKind::of(model.diffusion.betas);
        let settings = [
            ("--seed", self.seed.to_string(), train.seed.to_string()),
            (
                "--keypoints",
                asked.keypoints.to_string(),
                model.keypoints.to_string(),
            ),
            (
                "--surface",
                asked.surface.to_string(),
                model.surface.to_string(),
            ),
            (
                "--schedule",
                self.schedule.name().into(),
                trained_schedule.name().into(),
            ),
            (
                "--objects-per-batch",
                self.objects_per_batch.to_string(),
                train.objects_per_batch.to_string(),
            ),
            (
                "--grasps-per-object",
                self.grasps_per_object.to_string(),
                train.grasps_per_object.to_string(),
            ),
            ("--lr", self.lr.to_string(), train.lr.peak.to_string()),
            (
                "--clean-loss",
                format!("{:?}", self.clean_loss),
                format!("{:?}", train.clean_loss.map(|c| c.weight)),
            ),
        ];
        if let Some((flag, a, t)) = settings.into_iter().find(|(_, a, t)| a != t) {
            return Err(differs(flag, a, t));
        }
        if asked != *model {
            let trained = ModelSize::of(model).map_or("a custom network", ModelSize::name);
            return Err(differs("--size", self.size.name().into(), trained.into()));
        }
        if self.steps < ckpt.meta.step {
            return Err(ModelError::config(
                "--steps",
                format!(
                    "{} is fewer than the {} updates the checkpoint has done",
                    self.steps, ckpt.meta.step
                ),
            ));
        }
        Ok(())
    }
}

/// A sampling run (`gagrasp sample`): grasps for one object, written to `out`.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleJob {
    /// A checkpoint directory or a training output directory.
    pub checkpoint: PathBuf,
    /// The object mesh (metres): the model sees samples of its surface and guidance uses its
    /// signed distance.
    pub object: Option<PathBuf>,
    /// The object as a point cloud for the model to see instead of the mesh's samples.
    pub cloud: Option<PathBuf>,
    /// Multiply the object's coordinates by this factor (0.001 for files in millimetres).
    pub scale: f64,
    /// How to sample.
    pub options: SamplerOptions,
    /// The post-sampling polish (needs the mesh; `None`: none).
    pub polish: Option<synth::PolishConfig>,
    /// Output directory (grasps.json, grasps.pt).
    pub out: PathBuf,
}

/// What `train` did.
#[derive(Clone, Debug)]
pub struct TrainOutcome {
    pub summary: TrainSummary,
    pub parameters: usize,
    pub grasps: usize,
    pub objects: usize,
    /// What the user should know about the data ([`crate::data::dataset_warnings`]).
    pub warnings: Vec<String>,
}

/// What `sample` wrote.
#[derive(Clone, Debug)]
pub struct SampleOutcome {
    pub grasps: GraspSet,
    pub json: PathBuf,
    pub pt: PathBuf,
    /// What the user should know about the result (an object outside the training sizes).
    pub warnings: Vec<String>,
}

/// The lock a training run holds in its output directory (one run per directory).
pub const TRAIN_LOCK: &str = ".train.lock";

fn shadowhand() -> Result<Arc<HandModel>> {
    Ok(Arc::new(HandModel::shadowhand()?))
}

/// Trains (or resumes) `job`, reporting to `observer`.
pub fn run_train(job: &TrainJob, observer: &mut dyn TrainObserver) -> Result<TrainOutcome> {
    let _lock = geom::OutputLock::acquire(&job.out, TRAIN_LOCK, "training run")?;
    let warnings = crate::data::dataset_warnings(&job.data)?;
    let mut trainer = trainer(job)?;
    let parameters = trainer.parameter_count();
    let summary = trainer.run(&job.out, observer)?;
    let (grasps, objects) = trainer_data_size(&trainer);
    Ok(TrainOutcome {
        summary,
        parameters,
        grasps,
        objects,
        warnings,
    })
}

/// The trainer of `job`: resumed from the checkpoint in `job.out` with `job.resume`, new
/// otherwise (refusing a directory that already holds a checkpoint).
pub fn trainer(args: &TrainJob) -> Result<Trainer> {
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
        args.check_resume(&ckpt)?;
        let raw = load(ckpt.meta.model.cloud_points, args.seed)?;
        let dataset = GraspDataset::new(&raw, ckpt.meta.normaliser.clone())?;
        let trainer = Trainer::resume(&ckpt, dataset, hand.clone(), Some(args.steps))?;
        with_clean_loss(trainer, args, &hand)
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
        let cfg = args.model_config();
        let raw = load(cfg.cloud_points, args.seed)?;
        let norm = GraspDataset::fit_normaliser(&raw, hand.limits())?;
        let dataset = GraspDataset::new(&raw, norm)?;
        let mut tc = TrainConfig::new(args.seed, args.steps);
        tc.objects_per_batch = args.objects_per_batch;
        tc.grasps_per_object = args.grasps_per_object;
        tc.lr.peak = args.lr;
        tc.checkpoint_every = args.checkpoint_every;
        tc.clean_loss = args.clean_loss.map(CleanLossConfig::new);
        with_clean_loss(Trainer::new(&cfg, tc, dataset, hand.clone())?, args, &hand)
    }
}

/// `trainer` with its clean-grasp loss's object surfaces, when its configuration asks for that
/// loss: each dataset object's mesh, found as the data loader found it.
fn with_clean_loss(mut trainer: Trainer, args: &TrainJob, hand: &HandModel) -> Result<Trainer> {
    let Some(config) = trainer.config().clean_loss else {
        return Ok(trainer);
    };
    let dir = meshes_dir(&args.data, args.meshes.as_deref());
    let meshes = trainer
        .dataset()
        .objects
        .iter()
        .map(|o| Ok(geom::load_mesh(find_mesh(&dir, &o.name)?)?))
        .collect::<Result<Vec<_>>>()?;
    trainer.set_clean_loss(CleanGraspLoss::new(config, hand, &meshes)?)?;
    Ok(trainer)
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
    if ckpt.meta.hand != hand.name() {
        return Err(ModelError::checkpoint(
            &ckpt.dir,
            format!(
                "trained for the hand {:?}, this is {:?}",
                ckpt.meta.hand,
                hand.name()
            ),
        ));
    }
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

/// Samples grasps for `args`'s object and writes them (`gagrasp sample`), reporting each batch
/// to `progress`.
pub fn run_sample(args: &SampleJob, progress: &dyn SampleProgress) -> Result<SampleOutcome> {
    check_scale(args.scale)?;
    check_output_dir(&args.out)?;
    let hand = shadowhand()?;
    let ckpt = Checkpoint::open(&args.checkpoint)?;
    let model = load_denoiser(&ckpt, hand.clone())?;
    let object = SampleObject::load(args.object.as_deref(), args.cloud.as_deref(), args.scale)?;
    let sampled = sample_object(
        &model,
        &ckpt,
        &hand,
        &object,
        &args.options,
        args.polish.as_ref(),
        progress,
    )?;
    Ok(SampleOutcome {
        warnings: sampled.warnings,
        ..write_grasps(&args.out, &hand, &object.name, &sampled.grasps)?
    })
}

/// The scale of an object in metres (`gagrasp sample --scale`'s default): unscaled.
pub const DEFAULT_SCALE: f64 = 1.0;

/// Refuses a scale factor that is not finite and positive.
pub fn check_scale(scale: f64) -> Result<()> {
    if scale > 0.0 && scale.is_finite() {
        Ok(())
    } else {
        Err(ModelError::config(
            "--scale",
            format!("{scale} is not a positive factor"),
        ))
    }
}

/// The object of a sampling run: what the model sees (`cloud`, else samples of `mesh`'s
/// surface) and what guidance uses (`mesh`), named `name` in grasp files (and in the seed of the
/// surface samples).
#[derive(Clone, Debug)]
pub struct SampleObject {
    pub name: String,
    pub mesh: Option<geom::Mesh>,
    pub cloud: Option<geom::PointCloud>,
}

impl SampleObject {
    /// `gagrasp sample`'s object: the mesh and/or cloud files with their coordinates multiplied
    /// by `scale`, named after the cloud's file, else the mesh's.
    pub fn load(mesh: Option<&Path>, cloud: Option<&Path>, scale: f64) -> Result<Self> {
        check_scale(scale)?;
        let name = cloud.or(mesh).map_or_else(|| "object".into(), object_name);
        let mesh = mesh.map(|p| load_scaled_mesh(p, scale)).transpose()?;
        let cloud = match cloud {
            Some(path) => Some(scaled_cloud(geom::load_point_cloud(path)?, scale)?),
            None => None,
        };
        Ok(SampleObject { name, mesh, cloud })
    }
}

/// `cloud` with its coordinates multiplied by `scale` (refused unless finite and positive).
fn scaled_cloud(cloud: geom::PointCloud, scale: f64) -> Result<geom::PointCloud> {
    check_scale(scale)?;
    if scale == DEFAULT_SCALE {
        return Ok(cloud);
    }
    Ok(cloud.scaled(scale)?)
}

/// Grasps sampled for an object, with what the user should know about them.
#[derive(Clone, Debug)]
pub struct Sampled {
    pub grasps: GraspSet,
    /// An object outside the training objects' sizes, say.
    pub warnings: Vec<String>,
}

/// Samples grasps for `object` (`gagrasp sample` between reading and writing): the model sees
/// `object.cloud` resampled to the checkpoint's point count, else samples of `object.mesh`'s
/// surface; guidance (`opts.guidance > 0`) needs the mesh. Each batch is reported to `progress`.
/// With `polish`, `polish.oversample` times `opts.n` grasps are drawn, polished on the mesh and
/// the `opts.n` of lowest energy kept ([`polish_grasps`]); without a mesh `opts.n` are returned
/// unpolished, with a warning saying so.
pub fn sample_object(
    model: &GraspDenoiser,
    ckpt: &Checkpoint,
    hand: &Arc<HandModel>,
    object: &SampleObject,
    opts: &SamplerOptions,
    polish: Option<&synth::PolishConfig>,
    progress: &dyn SampleProgress,
) -> Result<Sampled> {
    let points = ckpt.meta.model.cloud_points;
    let cloud = match (&object.cloud, &object.mesh) {
        (Some(raw), _) => raw.resample(points, opts.seed)?,
        (None, Some(m)) => object_cloud(m, &object.name, points, opts.seed),
        (None, None) => {
            return Err(ModelError::config(
                "--object",
                "pass --object MESH or --cloud FILE",
            ))
        }
    };
    if opts.guidance > 0.0 && object.mesh.is_none() {
        return Err(ModelError::config(
            "--guidance",
            "physics guidance needs the object's surface: pass --object MESH as well",
        ));
    }
    let mut warnings: Vec<String> = ckpt
        .meta
        .size_warning(cloud_diagonal(cloud.iter().copied()))
        .into_iter()
        .collect();
    let polish = match (polish, &object.mesh) {
        (Some(config), Some(mesh)) => Some((config, mesh)),
        (Some(_), None) => {
            warnings.push(
                "grasps not polished: the polish needs the object's surface (give the mesh as well, or polish steps 0)"
                    .into(),
            );
            None
        }
        (None, _) => None,
    };
    let grasps = sample_for_cloud(
        model,
        ckpt,
        hand,
        &cloud,
        object.mesh.as_ref(),
        &drawn_options(opts, polish.map(|(config, _)| config)),
        progress,
    )?;
    let grasps = match polish {
        Some((config, mesh)) => polish_grasps(hand, mesh, &grasps, config, opts.seed, opts.n)?,
        None => grasps,
    };
    Ok(Sampled { grasps, warnings })
}

/// The options that draw the grasps `polish` chooses `opts.n` from: `opts` with
/// [`synth::PolishConfig::draws`] grasps (`opts.n` without a polish).
pub fn drawn_options(
    opts: &SamplerOptions,
    polish: Option<&synth::PolishConfig>,
) -> SamplerOptions {
    SamplerOptions {
        n: polish.map_or(opts.n, |p| p.draws(opts.n)),
        ..*opts
    }
}

/// Polishes sampled grasps on `mesh` with the synthesis energy ([`synth::polish`]): each descends
/// `config.steps` annealing steps from where the model put it, its contacts the nearest pads,
/// and the `keep` of lowest final energy are returned ([`synth::polish_best`]; a sampler draws
/// [`synth::PolishConfig::draws`] of them for `keep`). The object's polish target (its SDF: a
/// second or more to build) is kept for the next call, so sampling one object again and again
/// builds it once.
pub fn polish_grasps(
    hand: &HandModel,
    mesh: &geom::Mesh,
    grasps: &GraspSet,
    config: &synth::PolishConfig,
    seed: u64,
    keep: usize,
) -> Result<GraspSet> {
    let synth_hand = synth::SynthHand::new(hand.clone())?;
    let target = polish_target(mesh, config)?;
    Ok(synth::polish_best(
        &synth_hand,
        &target,
        grasps,
        config,
        seed,
        keep,
    )?)
}

/// The last polish target built, with the mesh hash and grid settings it was built for.
type TargetMemo = Option<(String, Arc<synth::PolishTarget>)>;
static LAST_TARGET: std::sync::Mutex<TargetMemo> = std::sync::Mutex::new(None);

fn polish_target(
    mesh: &geom::Mesh,
    config: &synth::PolishConfig,
) -> Result<Arc<synth::PolishTarget>> {
    let key = format!(
        "{} {} {} {}",
        mesh.content_hash(),
        config.sdf_resolution,
        config.sdf_padding,
        config.object_points
    );
    let mut memo = LAST_TARGET.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((k, target)) = memo.as_ref() {
        if *k == key {
            return Ok(target.clone());
        }
    }
    let target = Arc::new(synth::PolishTarget::new(mesh, config)?);
    *memo = Some((key, target.clone()));
    Ok(target)
}

/// Loads a mesh whose units are `scale` metres (1 for metres, 0.001 for millimetres): the
/// extent check that catches millimetre files applies after scaling.
pub fn load_scaled_mesh(path: &Path, scale: f64) -> Result<geom::Mesh> {
    if scale == DEFAULT_SCALE {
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
/// plus `penetration_weight` times this project's penetration term (refused unless finite and
/// >= 0).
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
/// `opts.seed`), and with `opts.guidance > 0` the mesh's physics loss guides sampling. Each batch
/// is reported to `progress`.
pub fn sample_for_mesh(
    model: &GraspDenoiser,
    ckpt: &Checkpoint,
    hand: &Arc<HandModel>,
    (mesh, name): (&geom::Mesh, &str),
    opts: &SamplerOptions,
    progress: &dyn SampleProgress,
) -> Result<GraspSet> {
    let cloud = object_cloud(mesh, name, ckpt.meta.model.cloud_points, opts.seed);
    sample_for_cloud(model, ckpt, hand, &cloud, Some(mesh), opts, progress)
}

/// Grasps for an object the model sees as `cloud` (object frame, metres, the checkpoint's point
/// count). With `opts.guidance > 0`, the loss of `mesh` ([`guidance_loss`] of
/// `opts.guidance_penetration`) guides the last steps:
/// mu_hat = mu - lambda grad L_phys (`diffphys::PhysLoss`, paper section 4.3; descent, where the
/// paper prints +). Each batch is reported to `progress`.
pub fn sample_for_cloud(
    model: &GraspDenoiser,
    ckpt: &Checkpoint,
    hand: &Arc<HandModel>,
    cloud: &[[f64; 3]],
    mesh: Option<&geom::Mesh>,
    opts: &SamplerOptions,
    progress: &dyn SampleProgress,
) -> Result<GraspSet> {
    let phys = guidance_loss(opts.guidance_penetration)?;
    let sampler = Sampler::new(model, &ckpt.meta.normaliser)?;
    match mesh {
        Some(mesh) if opts.guidance > 0.0 => {
            let field = diffphys::ObjectField::from_mesh(mesh, &diffphys::FieldOptions::default())
                .map_err(|e| ModelError::Guidance(e.to_string()))?;
            let loss = diffphys::PhysLoss::new(&field, hand, phys)
                .map_err(|e| ModelError::Guidance(e.to_string()))?;
            let guidance = PhysGuidance::new(loss);
            sampler.sample_observed(cloud, opts, Some(&guidance as &dyn Guidance), progress)
        }
        _ => sampler.sample_observed(cloud, opts, None, progress),
    }
}

/// The object name of a mesh path (its file stem).
pub fn object_name(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "object".into(), |s| s.to_string_lossy().into_owned())
}

/// Writes `grasps.json` (the project's grasp file) and `grasps.pt` (MultiDex layout) into `out`,
/// both or neither ([`geom::write_atomic_all`]).
pub fn write_grasps(
    out: &Path,
    hand: &HandModel,
    object: &str,
    grasps: &GraspSet,
) -> Result<SampleOutcome> {
    std::fs::create_dir_all(out).map_err(|e| ModelError::io(out, "cannot create", e))?;
    let json = out.join("grasps.json");
    let objects = vec![object.to_string(); grasps.len()];
    let file = GraspFile::new(hand, grasps, objects.clone());
    let json_bytes = file.to_json(&json.display().to_string())?;
    let pt = out.join("grasps.pt");
    let pt_bytes = multidex_file(hand, grasps, &objects).to_bytes()?;
    geom::write_atomic_all(&[(&json, &json_bytes), (&pt, &pt_bytes)])?;
    Ok(SampleOutcome {
        grasps: grasps.clone(),
        json,
        pt,
        warnings: Vec::new(),
    })
}

/// Refuses an output directory that cannot be written (a file in its place, a parent that is a
/// file, no permission) before any work, creating nothing: a probe file is written and removed in
/// the directory, or, when it does not exist yet, in its nearest existing ancestor.
pub fn check_output_dir(out: &Path) -> Result<()> {
    let fault = |message: &str| {
        ModelError::io(
            out,
            "cannot write into",
            std::io::Error::other(message.to_string()),
        )
    };
    let existing = out
        .ancestors()
        .map(|a| {
            if a.as_os_str().is_empty() {
                Path::new(".")
            } else {
                a
            }
        })
        .find(|a| a.exists())
        .unwrap_or(Path::new("."));
    if !existing.is_dir() {
        return Err(fault(&format!("{} is not a directory", existing.display())));
    }
    let probe = existing.join(format!(".gagrasp-write-probe.{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| ModelError::io(out, "cannot write into", e))?;
    std::fs::remove_file(&probe).map_err(|e| ModelError::io(&probe, "cannot remove", e))
}
