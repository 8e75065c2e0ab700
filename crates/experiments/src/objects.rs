//! The objects an experiment scores on: a synthesised dataset's test (or train) split, with
//! each mesh loaded once, its simulator model (convex decomposition cached on disk) and its size.

use crate::error::{ExperimentError, Result};
use model::data::{dataset_splits, find_mesh};
use sim::{DecompositionCache, ObjectModel};
use std::path::Path;

/// One object to score on.
pub struct TestObject {
    /// `dataset+object`.
    pub name: String,
    pub mesh: geom::Mesh,
    pub model: ObjectModel,
    /// Bounding-box diagonal (m).
    pub diagonal_m: f64,
}

/// The objects of split `part` (`"train"` or `"test"`) of the dataset in `data`, meshes found under
/// `meshes` (MultiDex layout), in name order; at most `limit` of them (evenly spaced) if given.
pub fn split_objects(
    data: &Path,
    meshes: &Path,
    part: &str,
    limit: Option<usize>,
    cache: &Path,
) -> Result<Vec<TestObject>> {
    let splits = dataset_splits(data)?.ok_or_else(|| {
        ExperimentError::Input(format!(
            "{}: no manifest.json, so no train/test split (run `gagrasp synth` or pass a synthesised dataset)",
            data.display()
        ))
    })?;
    let mut names: Vec<&String> = splits
        .iter()
        .filter(|(_, s)| s.as_str() == part)
        .map(|(n, _)| n)
        .collect();
    if names.is_empty() {
        return Err(ExperimentError::Input(format!(
            "{}: the manifest lists no {part} objects",
            data.display()
        )));
    }
    if let Some(k) = limit.filter(|&k| k > 0 && k < names.len()) {
        let step = names.len() as f64 / k as f64;
        names = (0..k).map(|i| names[(i as f64 * step) as usize]).collect();
    }
    let decomposition = DecompositionCache::with_dir(cache);
    names
        .into_iter()
        .map(|name| {
            let path = find_mesh(meshes, name)?;
            let mesh = geom::load_mesh(&path)?;
            let extent = mesh.bounds().extent();
            let diagonal_m = (extent[0].powi(2) + extent[1].powi(2) + extent[2].powi(2)).sqrt();
            let model = ObjectModel::new(name.clone(), mesh.clone(), &decomposition)?;
            Ok(TestObject {
                name: name.clone(),
                mesh,
                model,
                diagonal_m,
            })
        })
        .collect()
}
