//! Grasp files chosen by their extension: the project's JSON (`.json`), its `.npz` form and
//! MultiDex `.pt`, read strictly (every grasp of `9 + n` finite floats, joints reordered to the
//! hand's) and written atomically.

use std::path::Path;

use crate::error::{HandError, Result};
use crate::grasp_set::GraspSet;
use crate::hand_model::HandModel;
use crate::io::grasp_file::GraspFile;
use crate::io::multidex::{MultiDexFile, MultiDexItem};

/// The formats, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Json,
    Npz,
    Pt,
}

fn format_of(path: &Path) -> Result<Format> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    match ext.as_str() {
        "json" => Ok(Format::Json),
        "npz" => Ok(Format::Npz),
        "pt" => Ok(Format::Pt),
        other => Err(HandError::format(
            path.display().to_string(),
            "grasp file",
            format!("unsupported grasp file extension {other:?} (expected .json, .npz or .pt)"),
        )),
    }
}

/// Reads `path` by its extension; a MultiDex `.pt` holds grasps in `hand`'s joint order and names
/// their objects.
pub fn read_grasp_file(path: &Path, hand: &HandModel) -> Result<GraspFile> {
    match format_of(path)? {
        Format::Json => GraspFile::read(path),
        Format::Npz => GraspFile::read_npz(path),
        Format::Pt => {
            let pt = MultiDexFile::read(path, hand.grasp_dim())?;
            let rows: Vec<&[f64]> = pt.items.iter().map(|i| i.q.as_slice()).collect();
            let objects = pt.items.iter().map(|i| i.object.clone()).collect();
            let file = GraspFile::new(hand, &GraspSet::from_rows(hand.dof(), rows)?, objects);
            file.validate(&path.display().to_string())?;
            Ok(file)
        }
    }
}

/// The MultiDex `.pt` layout of `grasps` of `hand`, `objects[i]` the object of grasp `i`.
pub fn multidex_file(hand: &HandModel, grasps: &GraspSet, objects: &[String]) -> MultiDexFile {
    let items = grasps
        .iter()
        .zip(objects)
        .map(|(g, object)| MultiDexItem {
            q: g.to_vec(),
            object: object.clone(),
            robot: hand.name().to_string(),
            object_rotation: None,
        })
        .collect();
    MultiDexFile::new(hand.name(), items)
}

/// Writes `grasps` of `hand` (its joint order), `objects[i]` the object of grasp `i`, to `path` in
/// the format of its extension, atomically. `.pt` stores f32, like MultiDex's own files.
pub fn write_grasp_file(
    path: &Path,
    hand: &HandModel,
    grasps: &GraspSet,
    objects: &[String],
) -> Result<()> {
    let format = format_of(path)?;
    if objects.len() != grasps.len() {
        return Err(HandError::shape(
            path.display().to_string(),
            format!("{} object names (one per grasp)", grasps.len()),
            objects.len().to_string(),
        ));
    }
    match format {
        Format::Json => GraspFile::new(hand, grasps, objects.to_vec()).write(path),
        Format::Npz => GraspFile::new(hand, grasps, objects.to_vec()).write_npz(path),
        Format::Pt => multidex_file(hand, grasps, objects).write(path),
    }
}
