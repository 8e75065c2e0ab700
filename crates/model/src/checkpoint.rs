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

use crate::config::ModelConfig;
use crate::error::{ModelError, Result};
use crate::normalise::GraspNormaliser;
use crate::trainer::TrainConfig;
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

impl Checkpoint {
    /// Writes a checkpoint into `out` atomically; returns its directory.
    pub fn save(out: &Path, meta: &CheckpointMeta, state: &TrainingState) -> Result<PathBuf> {
        std::fs::create_dir_all(out).map_err(dir_io(out, "cannot create"))?;
        let tmp = out.join(TMP);
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(dir_io(&tmp, "cannot remove"))?;
        }
        std::fs::create_dir_all(&tmp).map_err(dir_io(&tmp, "cannot create"))?;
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
        let save = |map: &HashMap<String, Tensor>, name: &str| -> Result<()> {
            let path = tmp.join(name);
            candle_core::safetensors::save(map, &path)
                .map_err(|e| ModelError::checkpoint(&path, format!("cannot write: {e}")))
        };
        save(&model, MODEL_FILE)?;
        save(&train, STATE_FILE)?;
        let json = serde_json::to_string_pretty(meta)
            .map_err(|e| ModelError::config("checkpoint config", e.to_string()))?;
        let cfg = tmp.join(CONFIG_FILE);
        std::fs::write(&cfg, json).map_err(dir_io(&cfg, "cannot write"))?;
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

    /// Opens the checkpoint at `path`: a checkpoint directory itself or a training output
    /// directory holding one.
    pub fn open(path: &Path) -> Result<Self> {
        let dir = if path.join(CONFIG_FILE).is_file() {
            path.to_path_buf()
        } else if path.join(DIR).join(CONFIG_FILE).is_file() {
            path.join(DIR)
        } else if path.join(OLD).join(CONFIG_FILE).is_file() {
            path.join(OLD)
        } else {
            return Err(ModelError::checkpoint(
                path,
                format!("no {CONFIG_FILE} here or in {DIR}/"),
            ));
        };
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
        Ok(Self { dir, meta })
    }

    /// Reads every tensor of one of the checkpoint's safetensors files.
    pub fn tensors(&self, file: &str) -> Result<HashMap<String, Tensor>> {
        let path = self.dir.join(file);
        if !path.is_file() {
            return Err(ModelError::checkpoint(&path, "file missing"));
        }
        candle_core::safetensors::load(&path, &Device::Cpu)
            .map_err(|e| ModelError::checkpoint(&path, format!("corrupt safetensors: {e}")))
    }

    /// Takes `prefix + name` for each target from `tensors` (read from `file`), checking shapes,
    /// and converts to `dtype`. A missing or mis-shaped tensor is an error naming both.
    pub fn take(
        &self,
        file: &str,
        tensors: &mut HashMap<String, Tensor>,
        prefix: &str,
        targets: &[(String, Var)],
        dtype: DType,
    ) -> Result<Vec<Tensor>> {
        let path = self.dir.join(file);
        targets
            .iter()
            .map(|(n, v)| {
                let key = format!("{prefix}{n}");
                let t = tensors.remove(&key).ok_or_else(|| {
                    ModelError::checkpoint(&path, format!("tensor {key} is missing"))
                })?;
                if t.dims() != v.dims() {
                    return Err(ModelError::checkpoint(
                        &path,
                        format!(
                            "tensor {key} has shape {:?}, the model expects {:?}",
                            t.dims(),
                            v.dims()
                        ),
                    ));
                }
                let values = t.to_dtype(DType::F64)?.flatten_all()?.to_vec1::<f64>()?;
                if values.iter().any(|x| !x.is_finite()) {
                    return Err(ModelError::checkpoint(
                        &path,
                        format!("tensor {key} holds NaN or infinite values"),
                    ));
                }
                Ok(t.to_dtype(dtype)?)
            })
            .collect()
    }

    /// Loads the EMA weights into `params` (for sampling); every tensor must match.
    pub fn load_model(&self, params: &[(String, Var)], dtype: DType) -> Result<()> {
        let mut tensors = self.tensors(MODEL_FILE)?;
        let values = self.take(MODEL_FILE, &mut tensors, "", params, dtype)?;
        if let Some(extra) = tensors.keys().min() {
            return Err(ModelError::checkpoint(
                self.dir.join(MODEL_FILE),
                format!("tensor {extra} is not a parameter of this model"),
            ));
        }
        for ((_, p), v) in params.iter().zip(values) {
            p.set(&v)?;
        }
        Ok(())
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
