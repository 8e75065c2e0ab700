//! Reading grasp files leniently: the file's structure must be sound, but each grasp is checked by the
//! evaluator on its own, so one NaN or short row becomes that grasp's error, not the file's.
//!
//! Formats: the project's JSON grasp file (`{"layout": "multidex33", "joint_names", "grasps", "objects"}`;
//! `null` or the strings `"NaN"`/`"inf"` stand for non-finite values), its `.npz` form, a plain `.npy`
//! `[..., 9 + n]` array (leading axes flattened, e.g. GenDexGrasp's `[52, 32, 33]`), and MultiDex `.pt` files.

use std::path::Path;

use hand::io::{read_npy, read_npz, MultiDexFile, NpyArray};
use hand::HandModel;
use serde_json::Value;

use crate::error::{Result, SimError};

/// Grasps as read, with the object each names (when the file names them). The rows are not yet
/// checked: one may be short or hold NaN, and the evaluator turns it into that grasp's error.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspInput {
    pub grasps: Vec<Vec<f64>>,
    pub objects: Vec<Option<String>>,
}

fn file_error(path: &Path, message: impl Into<String>) -> SimError {
    SimError::GraspFile {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Reads `path` by its extension (`.json`, `.npz`, `.npy`, `.pt`) for `hand`.
pub fn read_grasps(path: &Path, hand: &HandModel) -> Result<GraspInput> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    match ext.as_str() {
        "json" => read_json(path, hand),
        "npz" => read_npz_set(path, hand),
        "npy" => {
            let array = read_npy(path).map_err(|e| file_error(path, e.to_string()))?;
            rows(path, array)
        }
        "pt" => {
            let file = MultiDexFile::read(path, hand.grasp_dim())
                .map_err(|e| file_error(path, e.to_string()))?;
            Ok(GraspInput {
                objects: file.items.iter().map(|i| Some(i.object.clone())).collect(),
                grasps: file.items.into_iter().map(|i| i.q).collect(),
            })
        }
        other => Err(file_error(
            path,
            format!(
                "unsupported grasp file extension {other:?} (expected .json, .npz, .npy or .pt)"
            ),
        )),
    }
}

/// The rows of a numeric array `[..., N, D]`, naming no objects.
fn rows(path: &Path, array: NpyArray) -> Result<GraspInput> {
    match array {
        NpyArray::Numeric { shape, data } if shape.len() >= 2 && shape[shape.len() - 1] > 0 => {
            let d = shape[shape.len() - 1];
            let grasps: Vec<_> = data.chunks(d).map(<[f64]>::to_vec).collect();
            Ok(GraspInput {
                objects: vec![None; grasps.len()],
                grasps,
            })
        }
        NpyArray::Numeric { shape, .. } => Err(file_error(
            path,
            format!("grasp array of shape {shape:?}, expected [..., N, D] with D > 0"),
        )),
        _ => Err(file_error(path, "the grasp array is not numeric")),
    }
}

/// Reorders each row's joints from the file's `names` to the hand's order; rows of the wrong length are
/// kept as they are (the evaluator rejects them).
fn reorder(path: &Path, hand: &HandModel, names: &[String], grasps: &mut [Vec<f64>]) -> Result<()> {
    let hand_names = hand.joint_names();
    let perm: Vec<usize> = names
        .iter()
        .map(|n| {
            hand_names.iter().position(|h| h == n).ok_or_else(|| {
                file_error(
                    path,
                    format!(
                        "unknown joint name {n:?} (the hand's joints are {})",
                        hand_names.join(", ")
                    ),
                )
            })
        })
        .collect::<Result<_>>()?;
    for (k, name) in names.iter().enumerate() {
        if let Some(first) = names[..k].iter().position(|n| n == name) {
            return Err(file_error(
                path,
                format!("joint name {name:?} appears twice (entries {first} and {k})"),
            ));
        }
    }
    if perm.len() != hand_names.len() {
        return Err(file_error(
            path,
            format!(
                "{} joint names, the hand has {}",
                perm.len(),
                hand_names.len()
            ),
        ));
    }
    for g in grasps.iter_mut().filter(|g| g.len() == 9 + perm.len()) {
        let file_order = g.clone();
        for (k, &j) in perm.iter().enumerate() {
            g[9 + j] = file_order[9 + k];
        }
    }
    Ok(())
}

fn number(v: &Value) -> f64 {
    match v {
        Value::Number(n) => n.as_f64().unwrap_or(f64::NAN),
        Value::String(s) => match s.to_ascii_lowercase().as_str() {
            "inf" | "infinity" => f64::INFINITY,
            "-inf" | "-infinity" => f64::NEG_INFINITY,
            _ => f64::NAN,
        },
        _ => f64::NAN,
    }
}

fn read_json(path: &Path, hand: &HandModel) -> Result<GraspInput> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::Io {
        path: path.to_path_buf(),
        action: "cannot read",
        message: e.to_string(),
    })?;
    let root: Value =
        serde_json::from_str(&text).map_err(|e| file_error(path, format!("invalid JSON: {e}")))?;
    if let Some(layout) = root.get("layout") {
        if layout.as_str() != Some(hand::io::LAYOUT_MULTIDEX33) {
            return Err(file_error(
                path,
                format!("layout {layout}, expected \"multidex33\""),
            ));
        }
    }
    let rows = root
        .get("grasps")
        .and_then(Value::as_array)
        .ok_or_else(|| file_error(path, "no \"grasps\" array"))?;
    let mut grasps: Vec<_> = rows
        .iter()
        .map(|r| {
            r.as_array()
                .map(|a| a.iter().map(number).collect())
                .unwrap_or_default()
        })
        .collect();
    if let Some(names) = root.get("joint_names").and_then(Value::as_array) {
        let names: Vec<String> = names
            .iter()
            .map(|n| n.as_str().unwrap_or("").to_string())
            .collect();
        reorder(path, hand, &names, &mut grasps)?;
    }
    let objects = match root.get("objects").and_then(Value::as_array) {
        Some(o) if o.len() == grasps.len() => {
            o.iter().map(|v| v.as_str().map(str::to_string)).collect()
        }
        Some(o) => {
            return Err(file_error(
                path,
                format!("{} object names for {} grasps", o.len(), grasps.len()),
            ))
        }
        None => vec![None; grasps.len()],
    };
    Ok(GraspInput { grasps, objects })
}

fn read_npz_set(path: &Path, hand: &HandModel) -> Result<GraspInput> {
    let mut grasps = None;
    let mut objects = None;
    let mut names = None;
    for (name, array) in read_npz(path).map_err(|e| file_error(path, e.to_string()))? {
        match (name.as_str(), array) {
            ("grasps", a) => grasps = Some(rows(path, a)?.grasps),
            ("objects", NpyArray::Strings { data, .. }) => objects = Some(data),
            ("joint_names", NpyArray::Strings { data, .. }) => names = Some(data),
            _ => {}
        }
    }
    let mut grasps = grasps.ok_or_else(|| file_error(path, "no \"grasps\" array"))?;
    if let Some(n) = names {
        reorder(path, hand, &n, &mut grasps)?;
    }
    let objects = match objects {
        Some(o) if o.len() == grasps.len() => o.into_iter().map(Some).collect(),
        Some(o) => {
            return Err(file_error(
                path,
                format!("{} object names for {} grasps", o.len(), grasps.len()),
            ))
        }
        None => vec![None; grasps.len()],
    };
    Ok(GraspInput { grasps, objects })
}
