//! `BaselineTrainer`: either baseline's objective on batches grouped by object, with the same
//! optimisation as GAGrasp's `model::Trainer` (AdamW, warm-up + cosine learning rate, global-norm
//! clipping, EMA weights; `model::TrainConfig` holds the settings).
//!
//! Each update draws `objects_per_batch` distinct objects and `grasps_per_object` grasps of each
//! (with replacement), and minimises the mean over the batch of the model's loss: the epsilon MSE
//! (paper eq. 6) for the SceneDiffuser-like DDPM, `rec + beta KL` per grasp for the cVAE.
//!
//! The objects of a batch are forward- and back-propagated side by side (`model::sum_gradients`).
//!
//! Determinism: the parameters come from `seed`; update `k` draws its batch from ChaCha8 seeded
//! with `seed` on stream `k + 1`, including one seed per object for the model's own random draws,
//! so a run depends only on the seed and the data, not on the thread count.

use crate::baseline::{Baseline, BaselineConfig};
use crate::checkpoint::{self, BaselineMeta};
use crate::error::{BaselineError, Result};
use crate::generator::GraspGenerator;
use candle_core::Tensor;
use hand::HandModel;
use model::optim::{AdamW, Ema};
use model::progress::TrainObserver;
use model::trainer::{batch_objects, StepReport, TrainSummary};
use model::{GraspDataset, TrainConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The metrics CSV's name in the output directory.
pub const METRICS_FILE: &str = "metrics.csv";
const METRICS_HEADER: &str = "step,loss,lr,grad_norm,seconds";

/// One object's part of an update's batch.
struct ObjectDraw {
    /// Index into the dataset's objects.
    object: usize,
    /// Indices into its grasps (with replacement).
    picks: Vec<usize>,
    /// Seed of the model's own draws for this object (diffusion steps and noises, or the
    /// augmentation and the latent noise).
    seed: u64,
}

/// The training loop's state.
pub struct BaselineTrainer {
    cfg: TrainConfig,
    dataset: GraspDataset,
    model: Baseline,
    opt: AdamW,
    ema: Ema,
    hand: String,
    joint_names: Vec<String>,
    rows: Vec<String>,
}

impl BaselineTrainer {
    /// A fresh run of architecture `arch` named `name` on `dataset` (normalised with its own
    /// normaliser), parameters from `cfg.seed`.
    pub fn new(
        name: &str,
        arch: &BaselineConfig,
        cfg: TrainConfig,
        dataset: GraspDataset,
        hand: &HandModel,
    ) -> Result<Self> {
        cfg.validate()?;
        if cfg.clean_loss.is_some() {
            return Err(BaselineError::config(
                "training",
                "the baselines train on the epsilon objective only (no clean-grasp loss)",
            ));
        }
        if dataset.normaliser.joints() != arch.joints() || hand.dof() != arch.joints() {
            return Err(BaselineError::config(
                "training",
                format!(
                    "model has {} joints, data {}, hand {}",
                    arch.joints(),
                    dataset.normaliser.joints(),
                    hand.dof()
                ),
            ));
        }
        if let Some(o) = dataset
            .objects
            .iter()
            .find(|o| o.cloud.len() < arch.cloud_points())
        {
            return Err(BaselineError::shape(
                format!("cloud of {}", o.name),
                format!("at least {} points", arch.cloud_points()),
                o.cloud.len().to_string(),
            ));
        }
        let model = Baseline::new(name, arch, &dataset.normaliser, cfg.seed)?;
        let params = model.params().to_vec();
        let ema = Ema::new(&params, cfg.ema_decay)?;
        let opt = AdamW::new(params, cfg.adamw)?;
        Ok(Self {
            cfg,
            dataset,
            model,
            opt,
            ema,
            hand: hand.name().to_string(),
            joint_names: hand.joint_names().iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        })
    }

    /// Continues the run checkpointed in `out` (by [`Self::save`]) on `dataset`, which must be
    /// normalised as the checkpoint's was: parameters, AdamW moments, EMA weights, step and the
    /// metrics rows up to that step come back, so the run goes on exactly as an uninterrupted one.
    pub fn resume(out: &Path, dataset: GraspDataset, hand: &HandModel) -> Result<Self> {
        let (dir, meta) = checkpoint::read_meta(out)?;
        let cfg_file = dir.join(checkpoint::CONFIG_FILE);
        let cfg = meta.train.clone().ok_or_else(|| {
            BaselineError::checkpoint(&cfg_file, "no training config: not a training checkpoint")
        })?;
        let names: Vec<String> = hand.joint_names().iter().map(|s| s.to_string()).collect();
        meta.check_joints(&cfg_file, &names)?;
        if meta.normaliser != dataset.normaliser {
            return Err(BaselineError::checkpoint(
                &cfg_file,
                "the dataset's normaliser differs from the checkpoint's",
            ));
        }
        let mut t = Self::new(&meta.name, &meta.baseline, cfg, dataset, hand)?;
        let kind = meta.baseline.kind();
        let params = t.opt.params().to_vec();
        let state_file = dir.join(checkpoint::STATE_FILE);
        let mut state = model::checkpoint::read_tensors(&state_file)?;
        let raw = checkpoint::take(&state_file, &mut state, "param.", &params, kind)?;
        let m = checkpoint::take(&state_file, &mut state, "adam_m.", &params, kind)?;
        let v = checkpoint::take(&state_file, &mut state, "adam_v.", &params, kind)?;
        let step = model::checkpoint::saved_step(&state)?;
        if step != Some(meta.step as f64) {
            return Err(BaselineError::checkpoint(
                &state_file,
                format!(
                    "meta.step {step:?} disagrees with the config's step {}",
                    meta.step
                ),
            ));
        }
        let model_file = dir.join(checkpoint::MODEL_FILE);
        let mut weights = model::checkpoint::read_tensors(&model_file)?;
        let ema = checkpoint::take(&model_file, &mut weights, "", &params, kind)?;
        for ((_, p), r) in params.iter().zip(raw) {
            p.set(&r)?;
        }
        t.ema.restore(ema)?;
        t.opt.restore(m, v, meta.step)?;
        let metrics = out.join(METRICS_FILE);
        if let Ok(text) = std::fs::read_to_string(&metrics) {
            t.rows = text
                .lines()
                .skip(1)
                .filter(|l| {
                    l.split(',')
                        .next()
                        .and_then(|k| k.parse::<usize>().ok())
                        .is_some_and(|k| k <= meta.step)
                })
                .map(str::to_string)
                .collect();
        }
        Ok(t)
    }

    /// Updates done.
    pub fn step(&self) -> usize {
        self.opt.steps()
    }

    /// The model (raw, not EMA, weights).
    pub fn model(&self) -> &Baseline {
        &self.model
    }

    /// Number of trainable scalars.
    pub fn parameter_count(&self) -> usize {
        self.model
            .params()
            .iter()
            .map(|(_, p)| p.elem_count())
            .sum()
    }

    /// Update `k`'s batch: per object its grasp picks and the seed of its model's own draws.
    fn batch(&self, k: usize) -> Vec<ObjectDraw> {
        let (mut rng, objects) = batch_objects(&self.cfg, k, self.dataset.objects.len());
        objects
            .into_iter()
            .map(|object| {
                let n = self.dataset.objects[object].grasps.len();
                ObjectDraw {
                    object,
                    picks: (0..self.cfg.grasps_per_object)
                        .map(|_| rng.random_range(0..n))
                        .collect(),
                    seed: rng.random(),
                }
            })
            .collect()
    }

    /// One optimiser update.
    pub fn train_step(&mut self) -> Result<StepReport> {
        let start = Instant::now();
        let k = self.opt.steps();
        let batch = self.batch(k);
        let (sum, grads, terms) = model::sum_gradients(&batch, self.opt.params(), |d| {
            let obj = &self.dataset.objects[d.object];
            let mut rng = ChaCha8Rng::seed_from_u64(d.seed);
            self.model.object_loss(obj, &d.picks, &mut rng)
        })?;
        let count = terms.iter().sum::<usize>();
        if count == 0 {
            return Err(BaselineError::config("training", "empty batch"));
        }
        // the loss is the batch mean: the summed gradients are scaled by 1 / count below
        let value = sum / count as f64;
        if !value.is_finite() {
            return Err(BaselineError::non_finite(
                "training loss",
                format!("update {} gave {value}", k + 1),
            ));
        }
        let norm = self.opt.grad_norm(&grads)? / count as f64;
        if !norm.is_finite() {
            return Err(BaselineError::non_finite(
                "gradient norm",
                format!("update {} gave {norm}", k + 1),
            ));
        }
        let scale = if self.cfg.clip > 0.0 && norm > self.cfg.clip {
            self.cfg.clip / norm
        } else {
            1.0
        };
        let lr = self.cfg.lr.at(k);
        self.opt.step(&grads, lr, scale / count as f64)?;
        self.ema.update(self.opt.params(), k)?;
        let report = StepReport {
            step: k + 1,
            loss: value,
            lr,
            grad_norm: norm,
            seconds: start.elapsed().as_secs_f64(),
            clean: None,
        };
        self.rows.push(format!(
            "{},{},{},{},{}",
            report.step, report.loss, report.lr, report.grad_norm, report.seconds
        ));
        Ok(report)
    }

    fn meta(&self) -> BaselineMeta {
        BaselineMeta {
            format: checkpoint::FORMAT,
            name: self.model.name().to_string(),
            baseline: self.model.config(),
            normaliser: self.dataset.normaliser.clone(),
            train: Some(self.cfg.clone()),
            step: self.step(),
            hand: self.hand.clone(),
            joint_names: self.joint_names.clone(),
            latent_prior: self.model.latent_prior().cloned(),
        }
    }

    /// Writes a checkpoint of the EMA weights, the training state and the metrics so far into
    /// `out`.
    pub fn save(&self, out: &Path) -> Result<PathBuf> {
        let params = self.opt.params();
        let weights: Vec<(String, Tensor)> = params
            .iter()
            .zip(self.ema.weights())
            .map(|((n, _), e)| (n.clone(), e.clone()))
            .collect();
        let (m, v) = self.opt.moments();
        let mut state: Vec<(String, Tensor)> = Vec::with_capacity(3 * params.len() + 1);
        for (i, (n, p)) in params.iter().enumerate() {
            state.push((format!("param.{n}"), p.as_tensor().clone()));
            state.push((format!("adam_m.{n}"), m[i].clone()));
            state.push((format!("adam_v.{n}"), v[i].clone()));
        }
        state.push((
            model::checkpoint::STEP_KEY.into(),
            model::checkpoint::step_tensor(self.step())?,
        ));
        let dir = checkpoint::save_with_state(out, &self.meta(), &weights, &state)?;
        let mut csv = format!("{METRICS_HEADER}\n");
        for r in &self.rows {
            csv.push_str(r);
            csv.push('\n');
        }
        geom::write_atomic(&out.join(METRICS_FILE), csv.as_bytes())?;
        Ok(dir)
    }

    /// Trains to `cfg.steps`, checkpointing into `out` every `cfg.checkpoint_every` updates
    /// and at the end.
    pub fn run(&mut self, out: &Path, observer: &mut dyn TrainObserver) -> Result<TrainSummary> {
        let first = self.step();
        observer.start(first, self.cfg.steps);
        let mut losses = Vec::new();
        let mut seconds = 0.0;
        while self.step() < self.cfg.steps {
            let r = self.train_step()?;
            observer.step(&r);
            losses.push(r.loss);
            seconds += r.seconds;
            let every = self.cfg.checkpoint_every;
            if every > 0 && r.step % every == 0 && r.step < self.cfg.steps {
                let dir = self.save(out)?;
                observer.checkpoint(r.step, &dir);
            }
        }
        let dir = self.save(out)?;
        observer.checkpoint(self.step(), &dir);
        observer.finish();
        Ok(TrainSummary {
            first_step: first,
            last_step: self.step(),
            seconds_per_step: seconds / losses.len().max(1) as f64,
            losses,
            checkpoint: dir,
        })
    }

    /// The trained model with its EMA weights (what the checkpoint holds).
    pub fn into_generator(self) -> Result<Baseline> {
        for ((_, p), e) in self.opt.params().iter().zip(self.ema.weights()) {
            p.set(e)?;
        }
        Ok(self.model)
    }
}

/// Trains architecture `arch` (named `name`) on `dataset` with `cfg` (e.g.
/// `model::TrainConfig::new(seed, steps)`), checkpointing into `out`; returns the summary and
/// the trained (EMA) model.
pub fn train(
    dataset: GraspDataset,
    name: &str,
    arch: &BaselineConfig,
    cfg: TrainConfig,
    hand: &HandModel,
    out: &Path,
    observer: &mut dyn TrainObserver,
) -> Result<(TrainSummary, Baseline)> {
    let mut trainer = BaselineTrainer::new(name, arch, cfg, dataset, hand)?;
    let summary = trainer.run(out, observer)?;
    Ok((summary, trainer.into_generator()?))
}
