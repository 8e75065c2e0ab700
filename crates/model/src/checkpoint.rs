//! `Checkpoint`: a directory `OUT/checkpoint/` holding
//!
//! * `config.json`: the model and training configs, the normaliser, the hand, the step;
//! * `model.safetensors`: the EMA weights under the network's parameter names (what sampling
//!   loads);
//! * `train_state.safetensors`: the raw parameters (`param.NAME`), the AdamW moments
//!   (`adam_m.NAME`, `adam_v.NAME`) and `meta.step`, for an exact `--resume`.
//!
//! Writing is atomic: everything goes to `OUT/.checkpoint.tmp/`, the old directory is renamed to
//! `OUT/.checkpoint.old/`, the new one into place, and the old one removed; a reader that finds
//! only `.checkpoint.old` (a kill between the two renames) uses it.

use crate::config::{ModelConfig, TrainConfig};
use crate::error::{ModelError, Result};
use crate::normalise::GraspNormaliser;
use candle_core::{DType, Device, Tensor, Var};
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
/// The EMA weights' file name.
pub const MODEL_FILE: &str = "model.safetensors";
/// The training state's file name.
pub const STATE_FILE: &str = "train_state.safetensors";

/// What `config.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckpointMeta {
    pub format: u32,
    /// Optimiser updates taken.
    pub step: usize,
    pub model: ModelConfig,
    pub normaliser: GraspNormaliser,
    pub train: TrainConfig,
    /// The hand's name and joint order.
    pub hand: String,
    pub joint_names: Vec<String>,
    /// Bounding-box diagonals (m) of the smallest and largest training object (their point
    /// clouds); absent in checkpoints written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object_diagonals_m: Option<[f64; 2]>,
}

/// Relative slack of [`CheckpointMeta::size_warning`]: two point samplings of one surface differ
/// in their extreme points by about a percent.
pub const SIZE_MARGIN: f64 = 0.05;

impl CheckpointMeta {
    /// A warning when an object whose cloud has bounding-box diagonal `diagonal_m` lies more than
    /// [`SIZE_MARGIN`] outside the training objects' range: success falls off there
    /// (`docs/results/object-size.md`).
    pub fn size_warning(&self, diagonal_m: f64) -> Option<String> {
        let [lo, hi] = self.object_diagonals_m?;
        let side = if diagonal_m < lo * (1.0 - SIZE_MARGIN) {
            "smaller than the smallest"
        } else if diagonal_m > hi * (1.0 + SIZE_MARGIN) {
            "larger than the largest"
        } else {
            return None;
        };
        Some(format!(
            "the object is {:.1} cm across (bounding-box diagonal), {side} training object ({:.1} to {:.1} cm): expect fewer stable grasps",
            100.0 * diagonal_m,
            100.0 * lo,
            100.0 * hi
        ))
    }
}

/// The training state to save.
pub struct TrainingState<'a> {
    pub params: &'a [(String, Var)],
    pub ema: &'a [Tensor],
    pub adam_m: &'a [Tensor],
    pub adam_v: &'a [Tensor],
}

/// A checkpoint on disk.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    /// The checkpoint directory (`OUT/checkpoint`).
    pub dir: PathBuf,
    pub meta: CheckpointMeta,
}

fn dir_io<'a>(
    path: &'a Path,
    action: &'static str,
) -> impl FnOnce(std::io::Error) -> ModelError + 'a {
    move |e| ModelError::io(path, action, e)
}

/// Writes a checkpoint's files into `out/checkpoint` in one atomic move (the module doc's
/// protocol): `config` as [`CONFIG_FILE`] and each `(file name, tensors)` as safetensors; returns
/// the checkpoint directory.
pub fn write_dir(
    out: &Path,
    config: &str,
    files: &[(&str, HashMap<String, Tensor>)],
) -> Result<PathBuf> {
    std::fs::create_dir_all(out).map_err(dir_io(out, "cannot create"))?;
    let tmp = out.join(TMP);
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(dir_io(&tmp, "cannot remove"))?;
    }
    std::fs::create_dir_all(&tmp).map_err(dir_io(&tmp, "cannot create"))?;
    for (name, map) in files {
        let path = tmp.join(name);
        candle_core::safetensors::save(map, &path)
            .map_err(|e| ModelError::checkpoint(&path, format!("cannot write: {e}")))?;
    }
    let cfg = tmp.join(CONFIG_FILE);
    std::fs::write(&cfg, config).map_err(dir_io(&cfg, "cannot write"))?;
    let (dir, old) = (out.join(DIR), out.join(OLD));
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(dir_io(&old, "cannot remove"))?;
    }
    if dir.exists() {
        std::fs::rename(&dir, &old).map_err(dir_io(&dir, "cannot move aside"))?;
    }
    std::fs::rename(&tmp, &dir).map_err(dir_io(&tmp, "cannot move into place"))?;
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(dir_io(&old, "cannot remove"))?;
    }
    Ok(dir)
}

/// The checkpoint directory at `path`: a checkpoint directory itself, an output directory
/// holding one, or the `.checkpoint.old` a kill between the two renames left.
pub fn find_dir(path: &Path) -> Result<PathBuf> {
    [path.to_path_buf(), path.join(DIR), path.join(OLD)]
        .into_iter()
        .find(|d| d.join(CONFIG_FILE).is_file())
        .ok_or_else(|| ModelError::checkpoint(path, format!("no {CONFIG_FILE} here or in {DIR}/")))
}

/// Every tensor of the safetensors file `file`.
pub fn read_tensors(file: &Path) -> Result<HashMap<String, Tensor>> {
    if !file.is_file() {
        return Err(ModelError::checkpoint(file, "file missing"));
    }
    candle_core::safetensors::load(file, &Device::Cpu)
        .map_err(|e| ModelError::checkpoint(file, format!("corrupt safetensors: {e}")))
}

/// Takes `prefix + name` for each target from `tensors` (read from `file`), each checked for
/// presence, shape and finiteness, converted to `dtype`; `what` names the model in the errors
/// (`"model"`, `"ffhnet model"`).
pub fn take_tensors(
    file: &Path,
    tensors: &mut HashMap<String, Tensor>,
    prefix: &str,
    targets: &[(String, Var)],
    dtype: DType,
    what: &str,
) -> Result<Vec<Tensor>> {
    targets
        .iter()
        .map(|(n, v)| {
            let key = format!("{prefix}{n}");
            let t = tensors.remove(&key).ok_or_else(|| {
                ModelError::checkpoint(file, format!("tensor {key} of the {what} is missing"))
            })?;
            if t.dims() != v.dims() {
                return Err(ModelError::checkpoint(
                    file,
                    format!(
                        "tensor {key} has shape {:?}, the {what} expects {:?}",
                        t.dims(),
                        v.dims()
                    ),
                ));
            }
            let values = t.to_dtype(DType::F64)?.flatten_all()?.to_vec1::<f64>()?;
            if values.iter().any(|x| !x.is_finite()) {
                return Err(ModelError::checkpoint(
                    file,
                    format!("tensor {key} holds NaN or infinite values"),
                ));
            }
            Ok(t.to_dtype(dtype)?)
        })
        .collect()
}

/// Sets `params` from `file`'s tensors (converted to `dtype`); a missing, mis-shaped or
/// non-finite tensor, or one that is no parameter, is an error naming it.
pub fn load_params(file: &Path, params: &[(String, Var)], dtype: DType, what: &str) -> Result<()> {
    let mut tensors = read_tensors(file)?;
    let values = take_tensors(file, &mut tensors, "", params, dtype, what)?;
    if let Some(extra) = tensors.keys().min() {
        return Err(ModelError::checkpoint(
            file,
            format!("tensor {extra} is not a parameter of the {what}"),
        ));
    }
    for ((_, p), v) in params.iter().zip(values) {
        p.set(&v)?;
    }
    Ok(())
}

impl Checkpoint {
    /// Writes a checkpoint into `out` atomically; returns its directory.
    pub fn save(out: &Path, meta: &CheckpointMeta, state: &TrainingState) -> Result<PathBuf> {
        let model: HashMap<String, Tensor> = state
            .params
            .iter()
            .zip(state.ema)
            .map(|((n, _), e)| (n.clone(), e.clone()))
            .collect();
        let mut train: HashMap<String, Tensor> = HashMap::new();
        for (i, (n, p)) in state.params.iter().enumerate() {
            train.insert(format!("param.{n}"), p.as_tensor().detach());
            train.insert(format!("adam_m.{n}"), state.adam_m[i].clone());
            train.insert(format!("adam_v.{n}"), state.adam_v[i].clone());
        }
        train.insert(STEP_KEY.into(), step_tensor(meta.step)?);
        let json = serde_json::to_string_pretty(meta)
            .map_err(|e| ModelError::config("checkpoint config", e.to_string()))?;
        write_dir(out, &json, &[(MODEL_FILE, model), (STATE_FILE, train)])
    }

    /// Opens the checkpoint at `path`: a checkpoint directory itself or a training output
    /// directory holding one.
    pub fn open(path: &Path) -> Result<Self> {
        let dir = find_dir(path)?;
        let cfg = dir.join(CONFIG_FILE);
        let text = std::fs::read_to_string(&cfg).map_err(dir_io(&cfg, "cannot read"))?;
        let meta: CheckpointMeta = serde_json::from_str(&text)
            .map_err(|e| ModelError::checkpoint(&cfg, format!("invalid config: {e}")))?;
        if meta.format != FORMAT {
            return Err(ModelError::checkpoint(
                &cfg,
                format!("format {} is not the supported {FORMAT}", meta.format),
            ));
        }
        meta.model.validate()?;
        meta.normaliser
            .validate()
            .map_err(|e| ModelError::checkpoint(&cfg, format!("invalid normaliser: {e}")))?;
        Ok(Self { dir, meta })
    }

    /// Reads every tensor of one of the checkpoint's safetensors files.
    pub fn tensors(&self, file: &str) -> Result<HashMap<String, Tensor>> {
        read_tensors(&self.dir.join(file))
    }

    /// Takes `prefix + name` for each target from `tensors` (read from `file`)
    /// ([`take_tensors`]).
    pub fn take(
        &self,
        file: &str,
        tensors: &mut HashMap<String, Tensor>,
        prefix: &str,
        targets: &[(String, Var)],
        dtype: DType,
    ) -> Result<Vec<Tensor>> {
        take_tensors(
            &self.dir.join(file),
            tensors,
            prefix,
            targets,
            dtype,
            "model",
        )
    }

    /// Loads the EMA weights into `params` (for sampling); every tensor must match.
    pub fn load_model(&self, params: &[(String, Var)], dtype: DType) -> Result<()> {
        load_params(&self.dir.join(MODEL_FILE), params, dtype, "model")
    }
}

/// The key of the update count in a training-state file.
pub const STEP_KEY: &str = "meta.step";

/// The update count as a training-state tensor (under [`STEP_KEY`]).
pub fn step_tensor(step: usize) -> Result<Tensor> {
    Ok(Tensor::new(&[step as f64], &Device::Cpu)?)
}

/// The update count stored in a training state (`None` when absent or empty).
pub fn saved_step(state: &HashMap<String, Tensor>) -> Result<Option<f64>> {
    Ok(state
        .get(STEP_KEY)
        .map(|s| s.to_dtype(DType::F64).and_then(|s| s.to_vec1::<f64>()))
        .transpose()?
        .and_then(|s| s.first().copied()))
}

/// The model's parameters from a `VarMap`, sorted by name (a fixed order for the optimiser and
/// the checkpoint).
pub fn sorted_params(vars: &candle_nn::VarMap) -> Result<Vec<(String, Var)>> {
    let data = vars
        .data()
        .lock()
        .map_err(|_| ModelError::config("parameters", "the variable lock is poisoned"))?;
    let mut out: Vec<(String, Var)> = data.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}
