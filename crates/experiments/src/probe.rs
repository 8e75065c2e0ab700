//! Per-model cost figures (parameters, time per training update, peak memory). `params` measures
//! each model in a fresh process so that one model's peak resident memory is not another's: the
//! binary re-runs itself for one model ([`crate::Hooks::probe`]), and the child calls
//! [`run_probe`].

use crate::error::{ExperimentError, Result};
use crate::models::{ModelKind, ModelStore};
use baselines::BaselineTrainer;
use hand::HandModel;
use model::{GraspDataset, TrainConfig, Trainer};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::Instant;

/// Updates timed by a probe (after one untimed warm-up).
const UPDATES: usize = 3;

/// What a probe measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Probe {
    pub model: String,
    pub parameters: usize,
    pub seconds_per_update: f64,
    pub grasps_per_second: f64,
    pub peak_rss_mib: f64,
}

/// Peak resident set size of this process (MiB, `VmHWM` of `/proc/self/status`); NaN where unknown.
pub fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kib| kib / 1024.0)
}

/// Measures `kind` in this process (the child side of [`measure`]); GAGrasp at the architecture of
/// the store's checkpoint (or `gagrasp_size` without one).
pub fn run_probe(kind: ModelKind, store: &ModelStore, hand: &Arc<HandModel>) -> Result<Probe> {
    let mut tc = TrainConfig::new(store.seed, 100);
    tc.checkpoint_every = 0;
    type Step = Box<dyn FnMut() -> Result<()>>;
    let (parameters, mut step): (usize, Step) = match kind {
        ModelKind::Gagrasp => {
            let cfg = model::Checkpoint::open(&store.gagrasp_checkpoint)
                .map(|c| c.meta.model)
                .unwrap_or_else(|_| store.gagrasp_size.config());
            let data = dataset(store, hand, cfg.cloud_points)?;
            let mut trainer = Trainer::new(&cfg, tc.clone(), data, hand.clone())?;
            let n = trainer.parameter_count();
            (
                n,
                Box::new(move || {
                    trainer.train_step()?;
                    Ok(())
                }),
            )
        }
        ModelKind::TrainingGrasps => {
            return Err(ExperimentError::Input(
                "training-grasps learns nothing: there is no training update to measure".into(),
            ))
        }
        ModelKind::Baseline(preset) => {
            let config = preset.config();
            let data = dataset(store, hand, config.cloud_points())?;
            let mut trainer = BaselineTrainer::new(preset.name(), &config, tc.clone(), data, hand)?;
            let n = trainer.parameter_count();
            (
                n,
                Box::new(move || {
                    trainer.train_step()?;
                    Ok(())
                }),
            )
        }
    };
    step()?;
    let start = Instant::now();
    for _ in 0..UPDATES {
        step()?;
    }
    let seconds_per_update = start.elapsed().as_secs_f64() / UPDATES as f64;
    Ok(Probe {
        model: kind.name().to_string(),
        parameters,
        seconds_per_update,
        grasps_per_second: (tc.objects_per_batch * tc.grasps_per_object) as f64
            / seconds_per_update,
        peak_rss_mib: peak_rss_mib(),
    })
}

fn dataset(store: &ModelStore, hand: &Arc<HandModel>, points: usize) -> Result<GraspDataset> {
    let raw = store.training_objects(hand, 1.0, points)?;
    let normaliser = GraspDataset::fit_normaliser(&raw, hand.limits())?;
    Ok(GraspDataset::new(&raw, normaliser)?)
}

/// [`run_probe`] with the built-in hand: the measurement in this process (the peak memory is then
/// the process's, not the model's alone).
pub fn in_process(kind: ModelKind, store: &ModelStore) -> Result<Probe> {
    run_probe(kind, store, &Arc::new(HandModel::shadowhand()?))
}
