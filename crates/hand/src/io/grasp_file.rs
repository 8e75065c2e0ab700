//! The project's JSON grasp file:
//! `{"layout": "multidex33", "joint_names": [24 names], "grasps": [[33 floats], ...], "objects": [...]}`,
//! with any extra top-level fields (e.g. per-grasp `"energy"`) kept as they are.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{HandError, Result};
use crate::grasp_set::GraspSet;
use crate::hand_model::HandModel;
use geom::npy::{npy_f64, npy_strings, read_npz, write_npz, NpyArray};

/// The layout tag of `[t (3), r6 (6), q (n)]` vectors.
pub const LAYOUT_MULTIDEX33: &str = "multidex33";

/// A set of grasps with the object each belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspFile {
    pub layout: String,
    pub joint_names: Vec<String>,
    pub grasps: Vec<Vec<f64>>,
    pub objects: Vec<String>,
    /// Other fields, written back unchanged.
    #[serde(flatten)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

impl GraspFile {
    /// A file of `grasps` of `hand` (joint names in its coordinate order), `objects[i]` the
    /// object of grasp `i`.
    pub fn new(hand: &HandModel, grasps: &GraspSet, objects: Vec<String>) -> Self {
        GraspFile {
            layout: LAYOUT_MULTIDEX33.into(),
            joint_names: hand.joint_names().iter().map(|s| s.to_string()).collect(),
            grasps: grasps.iter().map(<[f64]>::to_vec).collect(),
            objects,
            extra: Default::default(),
        }
    }

    /// Reads and validates the structure (layout, lengths, finiteness).
    pub fn read(path: impl AsRef<Path>) -> Result<GraspFile> {
        let path = path.as_ref();
        let source = path.display().to_string();
        let text =
            std::fs::read_to_string(path).map_err(|e| HandError::io(path, "cannot read", e))?;
        let file: GraspFile = serde_json::from_str(&text)
            .map_err(|e| HandError::format(source.clone(), "grasp JSON", e.to_string()))?;
        file.validate(&source)?;
        Ok(file)
    }

    /// Checks the layout tag, that every grasp has `9 + joints` finite floats and that there is one object per grasp.
    pub fn validate(&self, source: &str) -> Result<()> {
        if self.layout != LAYOUT_MULTIDEX33 {
            return Err(HandError::format(
                source,
                "grasp JSON",
                format!("layout {:?}, expected {LAYOUT_MULTIDEX33:?}", self.layout),
            ));
        }
        let d = 9 + self.joint_names.len();
        for (i, g) in self.grasps.iter().enumerate() {
            if g.len() != d {
                return Err(HandError::shape(
                    source,
                    format!("grasps[{i}] of {d} floats"),
                    format!("{}", g.len()),
                ));
            }
            if let Some(k) = g.iter().position(|v| !v.is_finite()) {
                return Err(HandError::NonFinite {
                    source_name: source.into(),
                    location: format!("grasps[{i}][{k}]"),
                });
            }
        }
        if self.objects.len() != self.grasps.len() {
            return Err(HandError::shape(
                source,
                format!("{} object names (one per grasp)", self.grasps.len()),
                format!("{}", self.objects.len()),
            ));
        }
        Ok(())
    }

    /// The grasps in `hand`'s joint order: the file's joints may come in any order but must be
    /// exactly the hand's (an unknown or missing name is an error).
    pub fn grasps_for(&self, hand: &HandModel, source: &str) -> Result<GraspSet> {
        let names = hand.joint_names();
        let known = || names.join(", ");
        let mut perm = Vec::with_capacity(names.len());
        for n in &self.joint_names {
            let j = names
                .iter()
                .position(|h| h == n)
                .ok_or_else(|| HandError::UnknownJoint {
                    source_name: source.into(),
                    name: n.clone(),
                    known: known(),
                })?;
            perm.push(j);
        }
        if let Some(missing) = names.iter().enumerate().find(|(j, _)| !perm.contains(j)) {
            return Err(HandError::shape(
                source,
                format!("a value for joint {}", missing.1),
                "none".to_string(),
            ));
        }
        let mut set = GraspSet::new(names.len());
        let mut out = vec![0.0; 9 + names.len()];
        for g in &self.grasps {
            out[..9].copy_from_slice(&g[..9]);
            for (k, &j) in perm.iter().enumerate() {
                out[9 + j] = g[9 + k];
            }
            set.push(&out)?;
        }
        Ok(set)
    }

    /// Writes the grasps as `.npz`: `grasps` (`<f8`, `[N, 9 + n]`), `objects` and `joint_names` (`<U`).
    pub fn write_npz(&self, path: impl AsRef<Path>) -> Result<()> {
        let d = 9 + self.joint_names.len();
        let flat: Vec<f64> = self.grasps.iter().flatten().copied().collect();
        write_npz(
            path,
            &[
                ("grasps", npy_f64(&[self.grasps.len(), d], &flat)),
                ("objects", npy_strings(&self.objects)),
                ("joint_names", npy_strings(&self.joint_names)),
            ],
        )?;
        Ok(())
    }

    /// Reads a `.npz` written by [`GraspFile::write_npz`] (any float dtype for `grasps`) and validates it.
    pub fn read_npz(path: impl AsRef<Path>) -> Result<GraspFile> {
        let path = path.as_ref();
        let source = path.display().to_string();
        let mut grasps = None;
        let mut objects = None;
        let mut joint_names = None;
        for (name, array) in read_npz(path)? {
            match (name.as_str(), array) {
                ("grasps", NpyArray::Numeric { shape, data }) if shape.len() == 2 => {
                    grasps = Some(
                        data.chunks(shape[1].max(1))
                            .map(<[f64]>::to_vec)
                            .collect::<Vec<_>>(),
                    )
                }
                ("objects", NpyArray::Strings { data, .. }) => objects = Some(data),
                ("joint_names", NpyArray::Strings { data, .. }) => joint_names = Some(data),
                (other, _) if ["grasps", "objects", "joint_names"].contains(&other) => {
                    return Err(HandError::format(
                        source,
                        "grasp npz",
                        format!("array {other:?} has the wrong dtype or rank"),
                    ))
                }
                _ => {}
            }
        }
        let missing = |what: &str| {
            HandError::format(source.clone(), "grasp npz", format!("no {what:?} array"))
        };
        let file = GraspFile {
            layout: LAYOUT_MULTIDEX33.into(),
            joint_names: joint_names.ok_or_else(|| missing("joint_names"))?,
            grasps: grasps.ok_or_else(|| missing("grasps"))?,
            objects: objects.ok_or_else(|| missing("objects"))?,
            extra: Default::default(),
        };
        file.validate(&source)?;
        Ok(file)
    }

    /// Writes pretty JSON atomically.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        geom::write_atomic(path, &self.to_json(&path.display().to_string())?)?;
        Ok(())
    }

    /// The file as pretty-printed JSON bytes; `source` names it in an error.
    pub fn to_json(&self, source: &str) -> Result<Vec<u8>> {
        serde_json::to_vec_pretty(self)
            .map_err(|e| HandError::format(source, "grasp JSON", e.to_string()))
    }
}
