//! Baseline checkpoints: a directory `OUT/checkpoint/` holding
//!
//! * `config.json`: [`BaselineMeta`], the architecture tagged by kind, the normaliser, the
//!   training config and step, the hand and its joint order;
//! * `model.safetensors`: the (EMA) weights under the network's parameter names;
//! * `train_state.safetensors` (written by training): what an exact resume needs besides.
//!
//! Writing is atomic: both files go to `OUT/.checkpoint.tmp/`, the old directory is renamed to
//! `OUT/.checkpoint.old/`, the new one into place, and the old one removed; a reader that finds
//! only `.checkpoint.old` (a kill between the two renames) uses it. (GAGrasp's own checkpoints,
//! `model::Checkpoint`, have the same layout; opening one here is refused with a message saying
//! so.)

use crate::baseline::{Baseline, BaselineConfig};
use crate::error::{BaselineError, Result};
use crate::latent_prior::LatentPrior;
use candle_core::{DType, Device, Tensor, Var};
use model::{GraspNormaliser, TrainConfig};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The checkpoint format version.
pub const FORMAT: u32 = 1;
/// The checkpoint directory's name inside the output directory.
pub const DIR: &str = "checkpoint";
const TMP: &str = ".checkpoint.tmp";
const OLD: &str = ".checkpoint.old";
/// The JSON config's file name.
pub const CONFIG_FILE: &str = "config.json";
/// The weights' file name.
pub const MODEL_FILE: &str = "model.safetensors";
/// The training state's file name: raw parameters (`param.NAME`), AdamW moments (`adam_m.NAME`,
/// `adam_v.NAME`) and `meta.step`, for an exact resume.
pub const STATE_FILE: &str = "train_state.safetensors";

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

fn io<'a>(
    path: &'a Path,
    action: &'static str,
) -> impl FnOnce(std::io::Error) -> BaselineError + 'a {
    move |e| BaselineError::io(path, action, e)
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
    std::fs::create_dir_all(out).map_err(io(out, "cannot create"))?;
    let tmp = out.join(TMP);
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(io(&tmp, "cannot remove"))?;
    }
    std::fs::create_dir_all(&tmp).map_err(io(&tmp, "cannot create"))?;
    let map: HashMap<String, Tensor> = weights.iter().cloned().collect();
    let model = tmp.join(MODEL_FILE);
    candle_core::safetensors::save(&map, &model)
        .map_err(|e| BaselineError::checkpoint(&model, format!("cannot write: {e}")))?;
    if !state.is_empty() {
        let map: HashMap<String, Tensor> = state.iter().cloned().collect();
        let file = tmp.join(STATE_FILE);
        candle_core::safetensors::save(&map, &file)
            .map_err(|e| BaselineError::checkpoint(&file, format!("cannot write: {e}")))?;
    }
    let json = serde_json::to_string_pretty(meta)
        .map_err(|e| BaselineError::config("checkpoint config", e.to_string()))?;
    geom::write_atomic(&tmp.join(CONFIG_FILE), json.as_bytes())?;
    let (dir, old) = (out.join(DIR), out.join(OLD));
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(io(&old, "cannot remove"))?;
    }
    if dir.exists() {
        std::fs::rename(&dir, &old).map_err(io(&dir, "cannot move aside"))?;
    }
    std::fs::rename(&tmp, &dir).map_err(io(&tmp, "cannot move into place"))?;
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(io(&old, "cannot remove"))?;
    }
    Ok(dir)
}

/// The checkpoint directory at `path`: a checkpoint directory itself or an output directory
/// holding one.
pub fn find(path: &Path) -> Result<PathBuf> {
    [path.to_path_buf(), path.join(DIR), path.join(OLD)]
        .into_iter()
        .find(|d| d.join(CONFIG_FILE).is_file())
        .ok_or_else(|| {
            BaselineError::checkpoint(path, format!("no {CONFIG_FILE} here or in {DIR}/"))
        })
}

/// Reads the checkpoint's `config.json`.
pub fn read_meta(path: &Path) -> Result<(PathBuf, BaselineMeta)> {
    let dir = find(path)?;
    let cfg = dir.join(CONFIG_FILE);
    let text = std::fs::read_to_string(&cfg).map_err(io(&cfg, "cannot read"))?;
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

/// The tensors of `file` (a safetensors file of a checkpoint directory).
pub fn read_tensors(file: &Path) -> Result<HashMap<String, Tensor>> {
    if !file.is_file() {
        return Err(BaselineError::checkpoint(file, "file missing"));
    }
    candle_core::safetensors::load(file, &Device::Cpu)
        .map_err(|e| BaselineError::checkpoint(file, format!("corrupt safetensors: {e}")))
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
    targets
        .iter()
        .map(|(name, var)| {
            let key = format!("{prefix}{name}");
            let t = tensors.remove(&key).ok_or_else(|| {
                BaselineError::checkpoint(
                    file,
                    format!("tensor {key} of the {kind} model is missing"),
                )
            })?;
            if t.dims() != var.dims() {
                return Err(BaselineError::checkpoint(
                    file,
                    format!(
                        "tensor {key} has shape {:?}, the {kind} config expects {:?}",
                        t.dims(),
                        var.dims()
                    ),
                ));
            }
            let t = t.to_dtype(DType::F32)?;
            if t.flatten_all()?
                .to_vec1::<f32>()?
                .iter()
                .any(|v| !v.is_finite())
            {
                return Err(BaselineError::checkpoint(
                    file,
                    format!("tensor {key} holds NaN or infinite values"),
                ));
            }
            Ok(t)
        })
        .collect()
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
    let file = dir.join(MODEL_FILE);
    let mut tensors = read_tensors(&file)?;
    let kind = meta.baseline.kind();
    let weights = take(&file, &mut tensors, "", model.params(), kind)?;
    if let Some(extra) = tensors.keys().min() {
        return Err(BaselineError::checkpoint(
            &file,
            format!("tensor {extra} is not a parameter of the {kind} model"),
        ));
    }
    for ((_, var), t) in model.params().iter().zip(weights) {
        var.set(&t)?;
    }
    Ok(model)
}
