//! `Trainer`: the epsilon-prediction objective (paper eq. 6) on batches grouped by object.
//!
//! Each update draws `objects_per_batch` distinct objects and `grasps_per_object` grasps of each,
//! a step `t ~ U{0..T-1}` and `eps ~ N(0, I)` per grasp, runs the object encoder once per object
//! and the decoder on that object's grasps, and minimises
//! `L = mean |eps_theta(sqrt(alpha_bar_t) x_0 + sqrt(1 - alpha_bar_t) eps, O, t) - eps|^2`
//! with AdamW, warm-up + cosine learning rate, global-norm clipping and EMA weights. The objects
//! of a batch are forward- and back-propagated side by side ([`crate::sum_gradients`]). With
//! `clean_loss` in the configuration, the loss on the predicted clean grasp
//! ([`crate::clean_loss`]) is added; its object surfaces come with [`Trainer::set_clean_loss`].
//!
//! Determinism: the parameters come from `seed`; update `k` draws its batch from ChaCha8 seeded
//! with `seed` on stream `k + 1`, so the batches depend only on `(seed, k)` and a resumed run
//! replays exactly the updates an uninterrupted run would make.

use crate::checkpoint::{self, sorted_params, Checkpoint, CheckpointMeta, TrainingState};
use crate::clean_loss::{CleanGraspLoss, CleanLossInput, CleanLossTerms};
use crate::config::ModelConfig;
pub use crate::config::TrainConfig;
use crate::data::GraspDataset;
use crate::ddpm::Ddpm;
use crate::denoiser::GraspDenoiser;
use crate::error::{ModelError, Result};
use crate::normalise::grasp_len;
use crate::optim::{AdamW, Ema};
use crate::parallel::sum_gradients;
use crate::progress::TrainObserver;
pub use crate::progress::{CleanStepReport, StepReport};
use candle_core::{DType, Device, Tensor};
use gatr::ParamStore;
use hand::HandModel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// The metrics CSV's name in the output directory.
pub const METRICS_FILE: &str = "metrics.csv";
const METRICS_HEADER: &str =
    "step,loss,lr,grad_norm,seconds,clean_loss,clean_energy,clean_penetration_mm";

/// The random generator of update `k` (ChaCha8 seeded with `cfg.seed`, stream `k + 1`) and the
/// batch's `min(objects_per_batch, n_objects)` distinct objects, drawn from it by a partial
/// Fisher-Yates shuffle; the generator is left to draw the rest of the batch.
pub fn batch_objects(cfg: &TrainConfig, k: usize, n_objects: usize) -> (ChaCha8Rng, Vec<usize>) {
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    rng.set_stream(k as u64 + 1);
    let mut order: Vec<usize> = (0..n_objects).collect();
    let take = cfg.objects_per_batch.min(n_objects);
    for i in 0..take {
        let j = rng.random_range(i..n_objects);
        order.swap(i, j);
    }
    order.truncate(take);
    (rng, order)
}

/// One object's part of an update's batch.
struct ObjectDraw {
    /// Index into the dataset's objects.
    object: usize,
    /// Noisy normalised grasps `x_t`, flat `[B * d]`.
    xt: Vec<f32>,
    /// Their noise `eps`, flat `[B * d]`.
    eps: Vec<f32>,
    /// Their steps.
    t: Vec<usize>,
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainSummary {
    pub first_step: usize,
    pub last_step: usize,
    pub losses: Vec<f64>,
    pub seconds_per_step: f64,
    pub checkpoint: PathBuf,
}

/// The training loop's state.
pub struct Trainer {
    cfg: TrainConfig,
    dataset: GraspDataset,
    ddpm: Ddpm,
    model: GraspDenoiser,
    store: ParamStore,
    opt: AdamW,
    ema: Ema,
    hand: Arc<HandModel>,
    clean: Option<CleanGraspLoss>,
}

impl Trainer {
    /// A fresh run (parameters from `cfg.seed`).
    pub fn new(
        model_cfg: &ModelConfig,
        cfg: TrainConfig,
        dataset: GraspDataset,
        hand: Arc<HandModel>,
    ) -> Result<Self> {
        cfg.validate()?;
        if dataset.normaliser.joints() != model_cfg.joints || hand.dof() != model_cfg.joints {
            return Err(ModelError::config(
                "training",
                format!(
                    "model has {} joints, data {}, hand {}",
                    model_cfg.joints,
                    dataset.normaliser.joints(),
                    hand.dof()
                ),
            ));
        }
        let store = ParamStore::new(cfg.seed);
        let vb = store.var_builder(DType::F32, &Device::Cpu);
        let model = GraspDenoiser::new(vb, model_cfg, &dataset.normaliser, Some(hand.clone()))?;
        let params = sorted_params(store.var_map())?;
        let ema = Ema::new(&params, cfg.ema_decay)?;
        let opt = AdamW::new(params, cfg.adamw)?;
        Ok(Self {
            ddpm: model_cfg.diffusion.ddpm()?,
            cfg,
            dataset,
            model,
            store,
            opt,
            ema,
            hand,
            clean: None,
        })
    }

    /// Gives the clean-grasp loss its object surfaces (one target per dataset object, in its
    /// order); the configuration must ask for the loss, with the same settings.
    pub fn set_clean_loss(&mut self, loss: CleanGraspLoss) -> Result<()> {
        if self.cfg.clean_loss.as_ref() != Some(loss.config()) {
            return Err(ModelError::config(
                "clean-grasp loss",
                format!(
                    "the training configuration asks for {:?}, the loss given is {:?}",
                    self.cfg.clean_loss,
                    loss.config()
                ),
            ));
        }
        if loss.objects() != self.dataset.objects.len() {
            return Err(ModelError::config(
                "clean-grasp loss",
                format!(
                    "{} object surfaces for {} dataset objects",
                    loss.objects(),
                    self.dataset.objects.len()
                ),
            ));
        }
        self.clean = Some(loss);
        Ok(())
    }

    /// Continues the run checkpointed at `ckpt` on `dataset` (normalised with the checkpoint's
    /// normaliser by the caller), with `steps` total updates if given.
    pub fn resume(
        ckpt: &Checkpoint,
        dataset: GraspDataset,
        hand: Arc<HandModel>,
        steps: Option<usize>,
    ) -> Result<Self> {
        let meta = &ckpt.meta;
        if dataset.normaliser != meta.normaliser {
            return Err(ModelError::checkpoint(
                &ckpt.dir,
                "the dataset's normaliser differs from the checkpoint's",
            ));
        }
        let names: Vec<String> = hand.joint_names().iter().map(|s| s.to_string()).collect();
        if names != meta.joint_names {
            return Err(ModelError::checkpoint(
                &ckpt.dir,
                format!(
                    "joint names {:?} differ from the hand's {names:?}",
                    meta.joint_names
                ),
            ));
        }
        let mut cfg = meta.train.clone();
        if let Some(s) = steps {
            cfg.steps = s;
            cfg.lr.total = s;
        }
        let mut t = Self::new(&meta.model, cfg, dataset, hand)?;
        let mut state = ckpt.tensors(checkpoint::STATE_FILE)?;
        let params = t.opt.params().to_vec();
        let f = checkpoint::STATE_FILE;
        let raw = ckpt.take(f, &mut state, "param.", &params, DType::F32)?;
        let m = ckpt.take(f, &mut state, "adam_m.", &params, DType::F32)?;
        let v = ckpt.take(f, &mut state, "adam_v.", &params, DType::F32)?;
        let step = checkpoint::saved_step(&state)?;
        if step != Some(meta.step as f64) {
            return Err(ModelError::checkpoint(
                ckpt.dir.join(f),
                format!(
                    "meta.step {step:?} disagrees with the config's step {}",
                    meta.step
                ),
            ));
        }
        for ((_, p), r) in params.iter().zip(raw) {
            p.set(&r)?;
        }
        let mut mtensors = ckpt.tensors(checkpoint::MODEL_FILE)?;
        let ema = ckpt.take(
            checkpoint::MODEL_FILE,
            &mut mtensors,
            "",
            &params,
            DType::F32,
        )?;
        t.ema.restore(ema)?;
        t.opt.restore(m, v, meta.step)?;
        Ok(t)
    }

    /// Updates done.
    pub fn step(&self) -> usize {
        self.opt.steps()
    }

    /// The configuration.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }

    /// The network (raw, not EMA, weights).
    pub fn model(&self) -> &GraspDenoiser {
        &self.model
    }

    /// The parameter store.
    pub fn store(&self) -> &ParamStore {
        &self.store
    }

    /// The training data.
    pub fn dataset(&self) -> &GraspDataset {
        &self.dataset
    }

    /// Number of trainable scalars.
    pub fn parameter_count(&self) -> usize {
        self.opt.params().iter().map(|(_, p)| p.elem_count()).sum()
    }

    /// Update `k`'s batch: its objects, and per object the noisy grasps, their steps and noise.
    fn batch(&self, k: usize) -> Vec<ObjectDraw> {
        let (mut rng, objects) = batch_objects(&self.cfg, k, self.dataset.objects.len());
        let d = grasp_len(self.dataset.normaliser.joints());
        let steps = self.ddpm.steps();
        objects
            .into_iter()
            .map(|object| {
                let obj = &self.dataset.objects[object];
                let b = self.cfg.grasps_per_object;
                let mut draw = ObjectDraw {
                    object,
                    xt: Vec::with_capacity(b * d),
                    eps: Vec::with_capacity(b * d),
                    t: Vec::with_capacity(b),
                };
                for _ in 0..b {
                    let g = &obj.grasps[rng.random_range(0..obj.grasps.len())];
                    let t = rng.random_range(0..steps);
                    let eps: Vec<f32> = (0..d)
                        .map(|_| rng.sample::<f32, _>(rand_distr::StandardNormal))
                        .collect();
                    draw.xt.extend(self.ddpm.q_sample(g, t, &eps));
                    draw.eps.extend(eps);
                    draw.t.push(t);
                }
                draw
            })
            .collect()
    }

    /// One object's share of the batch loss, `sum |eps_theta - eps|^2 / count` (and its graph),
    /// `count` being the batch's number of noise components; with the clean-grasp loss, its
    /// gradient is added through a term of value 0 and that loss's figures are returned.
    fn object_loss(
        &self,
        draw: &ObjectDraw,
        count: usize,
        batch_grasps: usize,
    ) -> Result<(Tensor, Option<CleanLossTerms>)> {
        let obj = &self.dataset.objects[draw.object];
        let tokens = self.model.encode(&obj.cloud)?;
        let pred = self.model.predict_noise(&tokens, &draw.xt, &draw.t)?;
        let target = Tensor::from_vec(draw.eps.clone(), pred.shape(), &Device::Cpu)?;
        let loss = ((&pred - target)?.sqr()?.sum_all()? / count as f64)?;
        let Some(clean) = &self.clean else {
            return Ok((loss, None));
        };
        let eps: Vec<f64> = pred
            .flatten_all()?
            .to_vec1::<f32>()?
            .into_iter()
            .map(f64::from)
            .collect();
        let xt: Vec<f64> = draw.xt.iter().map(|&v| f64::from(v)).collect();
        let terms = clean.terms(
            &CleanLossInput {
                object: draw.object,
                centroid: obj.centroid,
                xt: &xt,
                t: &draw.t,
                eps: &eps,
                batch_grasps,
            },
            &self.dataset.normaliser,
            &self.ddpm,
        )?;
        let c: Vec<f32> = terms.cotangent.iter().map(|&v| v as f32).collect();
        let c = Tensor::from_vec(c, pred.shape(), &Device::Cpu)?;
        let surrogate = ((&pred - pred.detach())? * c)?.sum_all()?;
        Ok(((loss + surrogate)?, Some(terms)))
    }

    /// One optimiser update.
    pub fn train_step(&mut self) -> Result<StepReport> {
        let start = Instant::now();
        let k = self.opt.steps();
        let batch = self.batch(k);
        let count = batch.iter().map(|d| d.eps.len()).sum();
        if count == 0 {
            return Err(ModelError::config("training", "empty batch"));
        }
        if self.cfg.clean_loss.is_some() != self.clean.is_some() {
            return Err(ModelError::config(
                "clean-grasp loss",
                "the training configuration asks for it but no object surfaces were given (Trainer::set_clean_loss)",
            ));
        }
        let grasps = batch.iter().map(|d| d.t.len()).sum();
        let (value, grads, terms) = sum_gradients(&batch, self.opt.params(), |d| {
            self.object_loss(d, count, grasps)
        })?;
        let clean = clean_report(&terms);
        if !value.is_finite() {
            return Err(ModelError::NonFinite {
                what: "training loss".into(),
                detail: format!("update {} gave {value}", k + 1),
            });
        }
        let norm = self.opt.grad_norm(&grads)?;
        if !norm.is_finite() {
            return Err(ModelError::NonFinite {
                what: "gradient norm".into(),
                detail: format!("update {} gave {norm}", k + 1),
            });
        }
        let scale = if self.cfg.clip > 0.0 && norm > self.cfg.clip {
            self.cfg.clip / norm
        } else {
            1.0
        };
        let lr = self.cfg.lr.at(k);
        self.opt.step(&grads, lr, scale)?;
        self.ema.update(self.opt.params(), k)?;
        Ok(StepReport {
            step: k + 1,
            loss: value,
            lr,
            grad_norm: norm,
            seconds: start.elapsed().as_secs_f64(),
            clean,
        })
    }

    /// Writes a checkpoint into `out`.
    pub fn save(&self, out: &Path) -> Result<PathBuf> {
        let (m, v) = self.opt.moments();
        let meta = CheckpointMeta {
            format: checkpoint::FORMAT,
            step: self.step(),
            model: self.model.config().clone(),
            normaliser: self.dataset.normaliser.clone(),
            train: self.cfg.clone(),
            hand: self.hand.name().to_string(),
            joint_names: self
                .hand
                .joint_names()
                .iter()
                .map(|s| s.to_string())
                .collect(),
            object_diagonals_m: self.dataset.object_diagonals_m(),
        };
        Checkpoint::save(
            out,
            &meta,
            &TrainingState {
                params: self.opt.params(),
                ema: self.ema.weights(),
                adam_m: m,
                adam_v: v,
            },
        )
    }

    /// Trains to `cfg.steps`, appending to `out/metrics.csv` and checkpointing into `out`.
    pub fn run(&mut self, out: &Path, observer: &mut dyn TrainObserver) -> Result<TrainSummary> {
        std::fs::create_dir_all(out).map_err(|e| ModelError::io(out, "cannot create", e))?;
        let metrics = out.join(METRICS_FILE);
        self.prepare_metrics(&metrics)?;
        let first = self.step();
        observer.start(first, self.cfg.steps);
        let mut losses = Vec::new();
        let mut seconds = 0.0;
        let mut last_dir = None;
        while self.step() < self.cfg.steps {
            let r = self.train_step()?;
            append_line(&metrics, &metrics_row(&r))?;
            observer.step(&r);
            losses.push(r.loss);
            seconds += r.seconds;
            let every = self.cfg.checkpoint_every;
            if every > 0 && r.step % every == 0 && r.step < self.cfg.steps {
                let dir = self.save(out)?;
                observer.checkpoint(r.step, &dir);
                last_dir = Some(dir);
            }
        }
        if last_dir.is_none() || !losses.is_empty() {
            let dir = self.save(out)?;
            observer.checkpoint(self.step(), &dir);
            last_dir = Some(dir);
        }
        observer.finish();
        Ok(TrainSummary {
            first_step: first,
            last_step: self.step(),
            seconds_per_step: seconds / losses.len().max(1) as f64,
            losses,
            checkpoint: last_dir.unwrap_or_else(|| out.join(checkpoint::DIR)),
        })
    }

    /// Keeps the metrics rows up to the current step (dropping rows a killed run wrote after its
    /// last checkpoint), or starts the file.
    fn prepare_metrics(&self, path: &Path) -> Result<()> {
        let step = self.step();
        let mut text = format!("{METRICS_HEADER}\n");
        if step > 0 && path.is_file() {
            let old = std::fs::read_to_string(path)
                .map_err(|e| ModelError::io(path, "cannot read", e))?;
            for line in old.lines().skip(1) {
                let s: Option<usize> = line.split(',').next().and_then(|s| s.parse().ok());
                if s.is_some_and(|s| s <= step) {
                    text.push_str(line);
                    text.push('\n');
                }
            }
        }
        geom::write_atomic(path, text.as_bytes())?;
        Ok(())
    }
}

/// The clean-grasp loss's figures over an update's objects (`None` without the loss).
fn clean_report(parts: &[Option<CleanLossTerms>]) -> Option<CleanStepReport> {
    let parts: Vec<&CleanLossTerms> = parts.iter().flatten().collect();
    if parts.is_empty() {
        return None;
    }
    let evaluated = parts.iter().map(|p| p.evaluated).sum::<usize>().max(1) as f64;
    Some(CleanStepReport {
        loss: parts.iter().map(|p| p.loss).sum(),
        energy: parts.iter().map(|p| p.energy_sum).sum::<f64>() / evaluated,
        penetration: parts.iter().map(|p| p.penetration_sum).sum::<f64>() / evaluated,
        skipped: parts.iter().map(|p| p.skipped).sum(),
    })
}

/// A metrics row ([`METRICS_HEADER`]; the clean-grasp columns empty without that loss).
fn metrics_row(r: &StepReport) -> String {
    let clean = r.clean.map_or_else(
        || ",,".to_string(),
        |c| format!("{},{},{}", c.loss, c.energy, 1e3 * c.penetration),
    );
    format!(
        "{},{},{},{},{},{clean}",
        r.step, r.loss, r.lr, r.grad_norm, r.seconds
    )
}

fn append_line(path: &Path, line: &str) -> Result<()> {
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(|e| ModelError::io(path, "cannot open", e))?;
    writeln!(f, "{line}").map_err(|e| ModelError::io(path, "cannot append to", e))
}
