//! Baseline checkpoints: a directory `OUT/checkpoint/` holding
//!
//! * `config.json`: [`BaselineMeta`], the architecture tagged by kind, the normaliser, the
//!   training config and step, the hand and its joint order;
//! * `model.safetensors`: the (EMA) weights under the network's parameter names;
//! * `train_state.safetensors` (written by training): what an exact resume needs besides.
//!
//! The directory is written and found as GAGrasp's own checkpoints are
//! (`model::checkpoint::write_dir`, atomic); opening a GAGrasp checkpoint here is refused with a
//! message saying so. The training state holds the raw parameters (`param.NAME`), AdamW moments
//! (`adam_m.NAME`, `adam_v.NAME`) and `meta.step`, for an exact resume.

use crate::baseline::{Baseline, BaselineConfig};
use crate::error::{BaselineError, Result};
use crate::latent_prior::LatentPrior;
use candle_core::{DType, Tensor, Var};
use model::{GraspNormaliser, TrainConfig};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The checkpoint format version.
pub const FORMAT: u32 = 1;
pub use model::checkpoint::{CONFIG_FILE, DIR, MODEL_FILE, STATE_FILE};

/// What `config.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BaselineMeta {
    /// [`FORMAT`].
    pub format: u32,
    /// The generator's name (a preset name such as `scenediffuser-matched`).
    pub name: String,
    /// The architecture, tagged by kind.
    pub baseline: BaselineConfig,
    /// The normalised frame the model was trained in.
    pub normaliser: GraspNormaliser,
    /// The training run (absent for a model saved untrained).
    pub train: Option<TrainConfig>,
    /// Optimiser updates taken.
    pub step: usize,
    /// The hand's name.
    pub hand: String,
    /// The hand's joint order.
    pub joint_names: Vec<String>,
    /// The FFHNet-like model's fitted latent prior (absent: `N(0, I)`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latent_prior: Option<LatentPrior>,
}

impl BaselineMeta {
    /// Refuses a hand whose joints are not `joint_names` (in order); `path` names the checkpoint.
    pub fn check_joints(&self, path: &Path, joint_names: &[String]) -> Result<()> {
        if self.joint_names == joint_names {
            return Ok(());
        }
        Err(BaselineError::checkpoint(
            path,
            format!(
                "trained for joints {:?}, the hand has {joint_names:?}",
                self.joint_names
            ),
        ))
    }
}

/// Writes `meta` and `weights` (parameter name, tensor) into `out/checkpoint` atomically;
/// returns the checkpoint directory.
pub fn save(out: &Path, meta: &BaselineMeta, weights: &[(String, Tensor)]) -> Result<PathBuf> {
    save_with_state(out, meta, weights, &[])
}

/// [`save`], plus the training state `state` (name, tensor) as [`STATE_FILE`] when it is not
/// empty, in the same atomic move.
pub fn save_with_state(
    out: &Path,
    meta: &BaselineMeta,
    weights: &[(String, Tensor)],
    state: &[(String, Tensor)],
) -> Result<PathBuf> {
    let json = serde_json::to_string_pretty(meta)
        .map_err(|e| BaselineError::config("checkpoint config", e.to_string()))?;
    let mut files = vec![(MODEL_FILE, weights.iter().cloned().collect())];
    if !state.is_empty() {
        files.push((STATE_FILE, state.iter().cloned().collect()));
    }
    Ok(model::checkpoint::write_dir(out, &json, &files)?)
}

/// Reads the checkpoint's `config.json`.
pub fn read_meta(path: &Path) -> Result<(PathBuf, BaselineMeta)> {
    let dir = model::checkpoint::find_dir(path)?;
    let cfg = dir.join(CONFIG_FILE);
    let text =
        std::fs::read_to_string(&cfg).map_err(|e| BaselineError::io(&cfg, "cannot read", e))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| BaselineError::checkpoint(&cfg, format!("invalid JSON: {e}")))?;
    if value.get("baseline").is_none() && value.get("model").is_some() {
        return Err(BaselineError::checkpoint(
            &cfg,
            "this is a GAGrasp checkpoint (model::Checkpoint), not a baseline's; \
             open it with GagraspGenerator::open",
        ));
    }
    let meta: BaselineMeta = serde_json::from_value(value)
        .map_err(|e| BaselineError::checkpoint(&cfg, format!("invalid baseline config: {e}")))?;
    if meta.format != FORMAT {
        return Err(BaselineError::checkpoint(
            &cfg,
            format!("format {} is not the supported {FORMAT}", meta.format),
        ));
    }
    Ok((dir, meta))
}

/// Takes `prefix + name` for each of `targets` from `tensors` (read from `file`), each checked for
/// presence, shape and finiteness, as f32; `kind` names the model in the errors.
pub fn take(
    file: &Path,
    tensors: &mut HashMap<String, Tensor>,
    prefix: &str,
    targets: &[(String, Var)],
    kind: &str,
) -> Result<Vec<Tensor>> {
    Ok(model::checkpoint::take_tensors(
        file,
        tensors,
        prefix,
        targets,
        DType::F32,
        &format!("{kind} model"),
    )?)
}

/// Loads the baseline checkpointed at `path` for a hand with joints `joint_names`: the
/// architecture from `config.json`, then every weight, each checked for presence, shape and
/// finiteness; a tensor the model does not have is an error too.
pub fn load(path: &Path, joint_names: &[String]) -> Result<Baseline> {
    let (dir, meta) = read_meta(path)?;
    meta.check_joints(&dir, joint_names)?;
    let mut model = Baseline::new(&meta.name, &meta.baseline, &meta.normaliser, 0)?;
    model
        .set_latent_prior(meta.latent_prior.clone())
        .map_err(|e| BaselineError::checkpoint(dir.join(CONFIG_FILE), e.to_string()))?;
    let kind = meta.baseline.kind();
    model::checkpoint::load_params(
        &dir.join(MODEL_FILE),
        model.params(),
        DType::F32,
        &format!("{kind} model"),
    )?;
    Ok(model)
}
