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
    let mut names = split_names(data, part)?;
    if let Some(k) = limit.filter(|&k| k > 0 && k < names.len()) {
        let step = names.len() as f64 / k as f64;
        names = (0..k)
            .map(|i| names[(i as f64 * step) as usize].clone())
            .collect();
    }
    let decomposition = DecompositionCache::with_dir(cache);
    names
        .into_iter()
        .map(|name| {
            let mesh = geom::load_mesh(find_mesh(meshes, &name)?)?;
            TestObject::new(name, mesh, &decomposition)
        })
        .collect()
}

/// The names of split `part` of the dataset in `data`, in name order.
fn split_names(data: &Path, part: &str) -> Result<Vec<String>> {
    let splits = dataset_splits(data)?.ok_or_else(|| {
        ExperimentError::Input(format!(
            "{}: no manifest.json, so no train/test split (run `gagrasp synth` or pass a synthesised dataset)",
            data.display()
        ))
    })?;
    let names: Vec<String> = splits
        .into_iter()
        .filter(|(_, s)| s.as_str() == part)
        .map(|(n, _)| n)
        .collect();
    if names.is_empty() {
        return Err(ExperimentError::Input(format!(
            "{}: the manifest lists no {part} objects",
            data.display()
        )));
    }
    Ok(names)
}

/// The smallest and largest bounding-box diagonal (m) of the meshes of split `part`.
pub fn split_diagonal_range(data: &Path, meshes: &Path, part: &str) -> Result<(f64, f64)> {
    let mut range = (f64::INFINITY, 0.0f64);
    for name in split_names(data, part)? {
        let d = diagonal(&geom::load_mesh(find_mesh(meshes, &name)?)?);
        range = (range.0.min(d), range.1.max(d));
    }
    Ok(range)
}

fn diagonal(mesh: &geom::Mesh) -> f64 {
    geom::vec3::norm(mesh.bounds().extent())
}

impl TestObject {
    /// `mesh` as object `name`, with its simulator model (decomposed through `decomposition`).
    pub fn new(name: String, mesh: geom::Mesh, decomposition: &DecompositionCache) -> Result<Self> {
        let model = ObjectModel::new(name.clone(), mesh.clone(), decomposition)?;
        Ok(TestObject {
            diagonal_m: diagonal(&mesh),
            name,
            mesh,
            model,
        })
    }

    /// The object scaled by `factor` about its mesh's origin (near the centre of mass), named
    /// `"NAME x FACTOR"` (the name seeds its point samples), decomposed afresh through the cache
    /// in `cache` (decompositions are keyed by mesh content).
    pub fn scaled(&self, factor: f64, cache: &Path) -> Result<TestObject> {
        if !(factor > 0.0 && factor.is_finite()) {
            return Err(ExperimentError::Input(format!(
                "object scale {factor} must be a positive number"
            )));
        }
        let unchecked = geom::MeshValidation {
            max_extent: f64::INFINITY,
            ..geom::MeshValidation::default()
        };
        let mesh = self
            .mesh
            .map_vertices(&unchecked, |v| geom::vec3::scale(v, factor))?;
        TestObject::new(
            format!("{} x{factor}", self.name),
            mesh,
            &DecompositionCache::with_dir(cache),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaled_objects_are_the_same_shape_at_another_size() {
        let mesh = geom::primitives::box_mesh([0.03, 0.04, 0.05]).unwrap();
        let object =
            TestObject::new("test+box".into(), mesh, &DecompositionCache::in_memory()).unwrap();
        let cache = std::env::temp_dir().join(format!("objects-scaled-{}", std::process::id()));
        let half = object.scaled(0.5, &cache).unwrap();
        assert_eq!(half.name, "test+box x0.5");
        assert!((half.diagonal_m - 0.5 * object.diagonal_m).abs() < 1e-12);
        assert!((half.mesh.volume() - object.mesh.volume() / 8.0).abs() < 1e-12);
        assert!((half.model.mesh_volume() - object.model.mesh_volume() / 8.0).abs() < 1e-9);
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let err = object.scaled(bad, &cache).err().expect("refused");
            assert!(err.to_string().contains("scale"), "{err}");
        }
        let _ = std::fs::remove_dir_all(cache);
    }
}
