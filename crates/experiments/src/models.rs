//! The models an experiment compares, trained on demand and cached: a model trained by an
//! experiment lives in `RUNS/<model>-f<fraction>-s<steps>-seed<seed>/`, so re-running an
//! experiment (or another one that needs the same model) loads it instead of training again.
//! Every model an experiment trains checkpoints every [`RESUME_EVERY`] updates, and an
//! experiment that finds an unfinished one resumes it exactly (GAGrasp through
//! `gagrasp train --resume`, the baselines through `BaselineTrainer::resume`), so a long
//! experiment can be stopped and continued.

use crate::error::{ExperimentError, Result};
use crate::ledger::{fingerprint, ModelIdentity};
use baselines::{
    Baseline, BaselineTrainer, GagraspGenerator, GraspGenerator, Preset, TrainingGrasps,
};
use hand::HandModel;
use model::data::{load_selection, DataSelection, RawObject, SplitPart};
use model::pipeline::{run_train, TrainJob};
use model::progress::TrainObserver;
use model::{GraspDataset, ModelSize, TrainConfig};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Updates between the checkpoints of a model an experiment trains.
pub const RESUME_EVERY: usize = 100;

/// The revision of the way experiments train their models, part of every trained model's
/// [`ModelIdentity`]: bump it with any change that gives a recipe other weights, so the score
/// ledger's entries of the old weights are no longer found.
pub const TRAINING_REVISION: u32 = 1;

/// The weights file of a model at `location` (a checkpoint directory, a run directory holding
/// one, or a file), if present.
fn weights_file(location: &Path) -> Option<PathBuf> {
    ["model.safetensors", "checkpoint/model.safetensors"]
        .iter()
        .map(|f| location.join(f))
        .chain(std::iter::once(location.to_path_buf()))
        .find(|p| p.is_file())
}

/// What training a run directory still needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TrainingLeft {
    /// Its checkpoint has reached the last update (or the model is never trained here).
    Nothing,
    /// It has a checkpoint from before the last update that can be resumed.
    Resume,
    /// It has no usable checkpoint: training starts from the first update.
    FromScratch,
}

/// What training the GAGrasp run in `dir` still needs.
fn training_left(dir: &Path) -> TrainingLeft {
    match model::Checkpoint::open(dir) {
        Ok(c) if c.meta.step >= c.meta.train.steps => TrainingLeft::Nothing,
        Ok(_) => TrainingLeft::Resume,
        Err(_) => TrainingLeft::FromScratch,
    }
}

/// What training the baseline run in `dir` still needs: a checkpoint without a training state
/// (written before baselines could resume) counts as finished only at its last update, and
/// before it as a start from scratch.
fn baseline_training_left(dir: &Path) -> TrainingLeft {
    match baselines::checkpoint::read_meta(dir) {
        Ok((_, meta)) if meta.train.as_ref().is_none_or(|t| meta.step >= t.steps) => {
            TrainingLeft::Nothing
        }
        Ok((ckpt, _)) if ckpt.join(baselines::checkpoint::STATE_FILE).is_file() => {
            TrainingLeft::Resume
        }
        Ok(_) | Err(_) => TrainingLeft::FromScratch,
    }
}

/// The file of a run folder that names the data the run trains on (the fingerprints of the
/// dataset's `manifest.json` and `grasps.json`, as in [`ModelStore::identity`]). The folder's name
/// says the recipe but not the data, so a runs folder reused with another dataset would otherwise
/// hand back models trained on the first.
pub const TRAINED_ON: &str = "trained_on.txt";

/// Where the training data and trained models are.
#[derive(Debug, Clone)]
pub struct ModelStore {
    pub data: PathBuf,
    pub meshes: PathBuf,
    pub runs: PathBuf,
    /// The GAGrasp checkpoint used as "the" GAGrasp model (the shipped one by default).
    pub gagrasp_checkpoint: PathBuf,
    pub seed: u64,
    /// Updates for models this store trains.
    pub steps: usize,
    /// Size of GAGrasp models this store trains.
    pub gagrasp_size: ModelSize,
}

/// A model of the comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    /// GAGrasp (the checkpoint for the full data; trained at `gagrasp_size` for fractions).
    Gagrasp,
    /// A baseline preset.
    Baseline(Preset),
    /// The object-agnostic control `training-grasps` (`baselines::TrainingGrasps`): grasps of
    /// random training objects, nothing learned.
    TrainingGrasps,
}

impl ModelKind {
    /// Parses `gagrasp` or a baseline preset name.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "gagrasp" => return Ok(ModelKind::Gagrasp),
            "training-grasps" => return Ok(ModelKind::TrainingGrasps),
            _ => {}
        }
        s.parse::<Preset>()
            .map(ModelKind::Baseline)
            .map_err(|e| ExperimentError::Input(format!("model {s:?}: {e}")))
    }

    /// The table name.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Gagrasp => "gagrasp",
            ModelKind::Baseline(p) => p.name(),
            ModelKind::TrainingGrasps => "training-grasps",
        }
    }
}

impl ModelStore {
    fn run_dir(&self, kind: ModelKind, fraction: f64) -> PathBuf {
        self.runs.join(format!(
            "{}-f{fraction}-s{}-seed{}",
            kind.name(),
            self.steps,
            self.seed
        ))
    }

    /// The model trained on `fraction` of each training object's grasps: GAGrasp at fraction 1
    /// is the store's checkpoint; everything else is trained here (or loaded if trained before).
    pub fn generator(
        &self,
        kind: ModelKind,
        fraction: f64,
        hand: &Arc<HandModel>,
        observer: &mut dyn TrainObserver,
    ) -> Result<Box<dyn GraspGenerator>> {
        match kind {
            ModelKind::Gagrasp if fraction >= 1.0 => Ok(Box::new(GagraspGenerator::open(
                "gagrasp",
                &self.gagrasp_checkpoint,
                hand.clone(),
            )?)),
            ModelKind::Gagrasp => {
                let dir = self.run_dir(kind, fraction);
                let left = training_left(&dir);
                self.claim_run(&dir, left)?;
                if left != TrainingLeft::Nothing {
                    let job = TrainJob {
                        resume: left == TrainingLeft::Resume,
                        ..self.gagrasp_train_job(fraction)
                    };
                    run_train(&job, observer)?;
                }
                Ok(Box::new(GagraspGenerator::open(
                    "gagrasp",
                    &dir,
                    hand.clone(),
                )?))
            }
            ModelKind::TrainingGrasps => {
                let points = model::ModelConfig::default().cloud_points;
                let raw = self.training_objects(hand, fraction, points)?;
                Ok(Box::new(TrainingGrasps::new(&raw, points)?))
            }
            ModelKind::Baseline(preset) => {
                let dir = self.run_dir(kind, fraction);
                let left = baseline_training_left(&dir);
                self.claim_run(&dir, left)?;
                if left == TrainingLeft::Nothing {
                    let names: Vec<String> =
                        hand.joint_names().iter().map(|s| s.to_string()).collect();
                    return Ok(Box::new(baselines::checkpoint::load(&dir, &names)?));
                }
                let mut trainer = if left == TrainingLeft::Resume {
                    BaselineTrainer::resume(
                        &dir,
                        self.baseline_dataset(preset, fraction, hand)?,
                        hand,
                    )?
                } else {
                    self.baseline_trainer(preset, fraction, hand)?
                };
                trainer.run(&dir, observer)?;
                let trained: Baseline = trainer.into_generator()?;
                Ok(Box::new(trained))
            }
        }
    }

    /// The training set of baseline `preset` on `fraction` of the data, in its own fitted frame.
    fn baseline_dataset(
        &self,
        preset: Preset,
        fraction: f64,
        hand: &HandModel,
    ) -> Result<GraspDataset> {
        let raw = self.training_objects(hand, fraction, preset.config().cloud_points())?;
        let normaliser = GraspDataset::fit_normaliser(&raw, hand.limits())?;
        Ok(GraspDataset::new(&raw, normaliser)?)
    }

    /// A fresh run of baseline `preset` on `fraction` of the data as this store trains it: its
    /// seed and update count, checkpointing every [`RESUME_EVERY`] updates.
    pub fn baseline_trainer(
        &self,
        preset: Preset,
        fraction: f64,
        hand: &HandModel,
    ) -> Result<BaselineTrainer> {
        let mut tc = TrainConfig::new(self.seed, self.steps);
        tc.checkpoint_every = RESUME_EVERY;
        let dataset = self.baseline_dataset(preset, fraction, hand)?;
        Ok(BaselineTrainer::new(
            preset.name(),
            &preset.config(),
            tc,
            dataset,
            hand,
        )?)
    }

    /// How this store trains the GAGrasp model on `fraction` of the data (from scratch; set
    /// `resume` to continue): the main checkpoint's choices (keypoints, surface features, noise
    /// schedule, clean-grasp loss) at the store's size, seed and update count, checkpointing every
    /// [`RESUME_EVERY`] updates.
    pub fn gagrasp_train_job(&self, fraction: f64) -> TrainJob {
        let main = model::Checkpoint::open(&self.gagrasp_checkpoint)
            .ok()
            .map(|c| c.meta);
        TrainJob {
            seed: self.seed,
            fraction,
            meshes: Some(self.meshes.clone()),
            steps: self.steps,
            size: self.gagrasp_size,
            keypoints: main.as_ref().is_some_and(|m| m.model.keypoints),
            surface: main.as_ref().is_some_and(|m| m.model.surface),
            clean_loss: main
                .as_ref()
                .and_then(|m| m.train.clean_loss.map(|c| c.weight)),
            schedule: main.map_or(model::ScheduleKind::Linear, |m| {
                model::ScheduleKind::of(m.model.diffusion.betas)
            }),
            checkpoint_every: RESUME_EVERY,
            ..TrainJob::new(
                self.data.clone(),
                self.run_dir(ModelKind::Gagrasp, fraction),
            )
        }
    }

    /// Whether `kind` at `fraction` has a checkpoint that stopped before its last update (an
    /// interrupted experiment): it resumes when its generator is built.
    pub fn is_unfinished(&self, kind: ModelKind, fraction: f64) -> bool {
        self.training_left(kind, fraction) == TrainingLeft::Resume
    }

    /// The training `kind` at `fraction` still needs; none for the store's GAGrasp checkpoint and
    /// the control, which are never trained here.
    fn training_left(&self, kind: ModelKind, fraction: f64) -> TrainingLeft {
        let dir = self.run_dir(kind, fraction);
        match kind {
            ModelKind::Gagrasp if fraction >= 1.0 => TrainingLeft::Nothing,
            ModelKind::Gagrasp => training_left(&dir),
            ModelKind::Baseline(_) => baseline_training_left(&dir),
            ModelKind::TrainingGrasps => TrainingLeft::Nothing,
        }
    }

    /// `fraction` of each training object's grasps, with clouds of `points` points.
    pub fn training_objects(
        &self,
        hand: &HandModel,
        fraction: f64,
        points: usize,
    ) -> Result<Vec<RawObject>> {
        let selection = DataSelection {
            part: SplitPart::Train,
            fraction,
            max_grasps: None,
        };
        Ok(load_selection(
            &self.data,
            Some(&self.meshes),
            hand,
            points,
            self.seed,
            &selection,
        )?)
    }

    /// What determines the weights of `kind` at `fraction`: the shipped checkpoint's bytes for
    /// GAGrasp at fraction 1; otherwise the recipe this store trains it with (the run's name,
    /// the training settings, [`TRAINING_REVISION`] and the fingerprint of the dataset's manifest
    /// and grasps).
    pub fn identity(&self, kind: ModelKind, fraction: f64) -> Result<ModelIdentity> {
        if kind == ModelKind::Gagrasp && fraction >= 1.0 {
            let file = weights_file(&self.gagrasp_checkpoint).ok_or_else(|| {
                ExperimentError::Input(format!(
                    "no GAGrasp weights in {}",
                    self.gagrasp_checkpoint.display()
                ))
            })?;
            return Ok(ModelIdentity::File(fingerprint(&file)?));
        }
        let data = self.data_identity()?;
        let name = match kind {
            ModelKind::TrainingGrasps => {
                format!("{}-f{fraction}-seed{}", kind.name(), self.seed)
            }
            _ => self
                .run_dir(kind, fraction)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
        };
        let settings = match kind {
            ModelKind::Gagrasp => {
                let a = self.gagrasp_train_job(fraction);
                format!(
                    " size {:?} keypoints {} surface {} schedule {:?} batch {}x{} lr {}",
                    a.size,
                    a.keypoints,
                    a.surface,
                    a.schedule,
                    a.objects_per_batch,
                    a.grasps_per_object,
                    a.lr
                )
            }
            _ => String::new(),
        };
        Ok(ModelIdentity::Recipe(format!(
            "{name} rev{TRAINING_REVISION}{settings} {data}"
        )))
    }

    /// The data a model of this store trains on: the fingerprints of the dataset's manifest and
    /// grasps.
    fn data_identity(&self) -> Result<String> {
        Ok(format!(
            "data {} {}",
            fingerprint(&self.data.join("manifest.json"))?,
            fingerprint(&self.data.join("grasps.json"))?
        ))
    }

    /// What [`ModelStore::generator`] checks and records before it loads, resumes or starts the
    /// training of `kind` at `fraction` (nothing for the store's GAGrasp checkpoint and the
    /// control): for a caller that trains such a run itself.
    pub fn claim(&self, kind: ModelKind, fraction: f64) -> Result<()> {
        match kind {
            ModelKind::Gagrasp if fraction >= 1.0 => Ok(()),
            ModelKind::TrainingGrasps => Ok(()),
            _ => self.claim_run(
                &self.run_dir(kind, fraction),
                self.training_left(kind, fraction),
            ),
        }
    }

    /// Checks that the run in `dir` was trained on this store's data ([`TRAINED_ON`]) before it is
    /// loaded or resumed, and records the data for a run that starts from scratch.
    fn claim_run(&self, dir: &Path, left: TrainingLeft) -> Result<()> {
        let data = self.data_identity()?;
        let stamp = dir.join(TRAINED_ON);
        let reuse = |why: String| {
            ExperimentError::Input(format!(
                "{}: {why}, not on {} ({data}); remove it or give another --runs",
                dir.display(),
                self.data.display()
            ))
        };
        match std::fs::read_to_string(&stamp) {
            Ok(s) if s.trim() == data => Ok(()),
            Ok(s) => Err(reuse(format!("trained on other data ({})", s.trim()))),
            Err(_) if left == TrainingLeft::FromScratch => {
                std::fs::create_dir_all(dir).map_err(|e| {
                    ExperimentError::Input(format!("{}: cannot create: {e}", dir.display()))
                })?;
                Ok(geom::write_atomic(&stamp, format!("{data}\n").as_bytes())?)
            }
            Err(_) => Err(reuse(format!(
                "a model without {TRAINED_ON}, so of unknown data"
            ))),
        }
    }

    /// Whether building the generator of `kind` at `fraction` trains it (from scratch or from an
    /// interrupted checkpoint): never for the store's GAGrasp checkpoint or the control.
    pub fn needs_training(&self, kind: ModelKind, fraction: f64) -> bool {
        self.training_left(kind, fraction) != TrainingLeft::Nothing
    }

    /// The fingerprint of the weights of `kind` at `fraction` when they are present and fully
    /// trained (`None` otherwise, and for the control, which has none).
    pub fn weights_fingerprint(&self, kind: ModelKind, fraction: f64) -> Option<String> {
        if kind == ModelKind::TrainingGrasps || self.needs_training(kind, fraction) {
            return None;
        }
        fingerprint(&weights_file(&self.location(kind, fraction))?).ok()
    }

    /// The runs directory of `kind` at `fraction` (for reports).
    pub fn location(&self, kind: ModelKind, fraction: f64) -> PathBuf {
        match kind {
            ModelKind::Gagrasp if fraction >= 1.0 => self.gagrasp_checkpoint.clone(),
            ModelKind::TrainingGrasps => self.data.join("grasps.json"),
            _ => self.run_dir(kind, fraction),
        }
    }
}

/// `path` for reports: relative to the working directory when inside it (so reports do not carry
/// this machine's absolute paths), marked when missing.
pub fn describe(path: &Path) -> String {
    let shown = std::fs::canonicalize(path)
        .ok()
        .and_then(|p| {
            let cwd = std::env::current_dir().ok()?.canonicalize().ok()?;
            p.strip_prefix(&cwd).ok().map(Path::to_path_buf)
        })
        .unwrap_or_else(|| path.to_path_buf());
    if path.exists() {
        shown.display().to_string()
    } else {
        format!("{} (not on this machine)", shown.display())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn store(root: &Path, grasps: &str) -> ModelStore {
        let data = root.join(format!("data-{grasps}"));
        std::fs::create_dir_all(&data).unwrap();
        std::fs::write(data.join("manifest.json"), "{}").unwrap();
        std::fs::write(data.join("grasps.json"), grasps).unwrap();
        ModelStore {
            data,
            meshes: root.join("meshes"),
            runs: root.join("runs"),
            gagrasp_checkpoint: root.join("checkpoint"),
            seed: 0,
            steps: 4,
            gagrasp_size: ModelSize::Tiny,
        }
    }

    #[test]
    fn a_run_trained_on_one_dataset_is_not_reused_for_another() {
        let root = std::env::temp_dir().join(format!("gagrasp-claim-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let (a, b) = (store(&root, "A"), store(&root, "B"));
        let dir = a.runs.join("ffhnet-f1-s4-seed0");
        a.claim_run(&dir, TrainingLeft::FromScratch).unwrap();
        // the same data resumes or loads it
        a.claim_run(&dir, TrainingLeft::Resume).unwrap();
        a.claim_run(&dir, TrainingLeft::Nothing).unwrap();
        // other data refuses it, whatever is left to train, and names both
        for left in [
            TrainingLeft::Nothing,
            TrainingLeft::Resume,
            TrainingLeft::FromScratch,
        ] {
            let e = b.claim_run(&dir, left).unwrap_err().to_string();
            assert!(
                e.contains("trained on other data") && e.contains("data-B"),
                "{e}"
            );
        }
        // a trained run that does not say its data is refused too
        let unknown = a.runs.join("scenediffuser-small-f1-s4-seed0");
        std::fs::create_dir_all(&unknown).unwrap();
        let e = a
            .claim_run(&unknown, TrainingLeft::Nothing)
            .unwrap_err()
            .to_string();
        assert!(e.contains(TRAINED_ON), "{e}");
        std::fs::remove_dir_all(&root).unwrap();
    }
}
