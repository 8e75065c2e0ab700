//! `GraspDataset`: grasps grouped by object, with each object's fixed 2048-point surface cloud, in
//! the normalised centroid frame.
//!
//! On disk (the synthesised dataset of issue 6): a directory of the project's grasp JSON files
//! (`{"layout": "multidex33", "joint_names", "grasps", "objects"}`, any number, read in name
//! order) and a `meshes/` directory where object `name` is found as `name.{stl,obj,ply}`,
//! `name/name.*`, or for MultiDex names `dataset+object` as `dataset/object/object.*`.

use crate::error::{ModelError, Result};
use crate::normalise::{centroid, GraspNormaliser};
use hand::io::GraspFile;
use hand::{GraspSet, HandModel};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Mesh file extensions tried, in order.
const MESH_EXTENSIONS: [&str; 3] = ["stl", "obj", "ply"];

/// One object's raw data: object-frame cloud (metres) and grasps `[t, r6, q]`.
#[derive(Clone, Debug, PartialEq)]
pub struct RawObject {
    pub name: String,
    pub cloud: Vec<[f64; 3]>,
    pub grasps: GraspSet,
}

/// One object's training data in the network frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectGrasps {
    pub name: String,
    /// The cloud's centroid `c` (object frame, metres).
    pub centroid: [f64; 3],
    /// `(p - c) / s` per cloud point.
    pub cloud: Vec<[f32; 3]>,
    /// Normalised grasps, each `9 + n` floats.
    pub grasps: Vec<Vec<f32>>,
}

/// The training set.
#[derive(Clone, Debug, PartialEq)]
pub struct GraspDataset {
    pub objects: Vec<ObjectGrasps>,
    pub normaliser: GraspNormaliser,
}

/// The bounding-box diagonal (m) of a point cloud (0 for an empty one).
pub fn cloud_diagonal(points: impl IntoIterator<Item = [f64; 3]>) -> f64 {
    let mut bounds = geom::Aabb::empty();
    points.into_iter().for_each(|p| bounds.grow(p));
    if bounds.min[0] > bounds.max[0] {
        return 0.0;
    }
    geom::vec3::norm(bounds.extent())
}

impl GraspDataset {
    /// The smallest and largest bounding-box diagonal (m) of the objects' clouds; `None` for an
    /// empty dataset.
    pub fn object_diagonals_m(&self) -> Option<[f64; 2]> {
        let s = self.normaliser.length_scale;
        self.objects
            .iter()
            .map(|o| s * cloud_diagonal(o.cloud.iter().map(|p| p.map(f64::from))))
            .fold(None, |range: Option<[f64; 2]>, d| {
                Some(range.map_or([d, d], |[lo, hi]| [lo.min(d), hi.max(d)]))
            })
    }

    /// Normalises `raw` with `normaliser` (objects without grasps are dropped).
    pub fn new(raw: &[RawObject], normaliser: GraspNormaliser) -> Result<Self> {
        let mut objects = Vec::with_capacity(raw.len());
        for o in raw.iter().filter(|o| !o.grasps.is_empty()) {
            if o.cloud.is_empty() {
                return Err(ModelError::config(
                    "dataset",
                    format!("object {} has an empty cloud", o.name),
                ));
            }
            let c = centroid(&o.cloud);
            let cloud = o
                .cloud
                .iter()
                .map(|&p| normaliser.normalise_point(p, c))
                .collect();
            let grasps = o
                .grasps
                .iter()
                .map(|g| normaliser.normalise(g, c))
                .collect::<Result<Vec<_>>>()?;
            objects.push(ObjectGrasps {
                name: o.name.clone(),
                centroid: c,
                cloud,
                grasps,
            });
        }
        if objects.is_empty() {
            return Err(ModelError::config("dataset", "no object has any grasp"));
        }
        Ok(Self {
            objects,
            normaliser,
        })
    }

    /// The normaliser fitted to `raw` ([`GraspNormaliser::fit`]: the reference point and the
    /// length scale of the grasps about each cloud's centroid) with the hand's joint limits.
    pub fn fit_normaliser(
        raw: &[RawObject],
        limits: &hand::JointLimits,
    ) -> Result<GraspNormaliser> {
        let mut centred = Vec::new();
        for o in raw {
            let c = centroid(&o.cloud);
            for g in &o.grasps {
                if g.len() < 9 {
                    return Err(ModelError::shape(
                        "grasp",
                        "at least 9 floats ([t 3, r6 6, ...])",
                        g.len().to_string(),
                    ));
                }
                let r6: [f64; 6] = core::array::from_fn(|i| g[3 + i]);
                centred.push(([g[0] - c[0], g[1] - c[1], g[2] - c[2]], r6));
            }
        }
        GraspNormaliser::fit(&centred, limits)
    }

    /// Total number of grasps.
    pub fn len(&self) -> usize {
        self.objects.iter().map(|o| o.grasps.len()).sum()
    }

    /// True when there are no grasps.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A stable 64-bit FNV-1a hash (seeds per object name).
pub fn name_hash(name: &str) -> u64 {
    bytes_hash(name.as_bytes())
}

/// The 64-bit FNV-1a hash of `bytes`: stable across runs, machines and versions (a file's
/// fingerprint, a seed from a name).
pub fn bytes_hash(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The candidate paths of object `name`'s mesh under `meshes`.
pub fn mesh_candidates(meshes: &Path, name: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for ext in MESH_EXTENSIONS {
        out.push(meshes.join(format!("{name}.{ext}")));
        out.push(meshes.join(name).join(format!("{name}.{ext}")));
        if let Some((set, obj)) = name.split_once('+') {
            out.push(meshes.join(set).join(obj).join(format!("{obj}.{ext}")));
            out.push(meshes.join(set).join(format!("{obj}.{ext}")));
        }
    }
    out
}

/// Finds object `name`'s mesh under `meshes`.
pub fn find_mesh(meshes: &Path, name: &str) -> Result<PathBuf> {
    let candidates = mesh_candidates(meshes, name);
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .ok_or_else(|| {
            ModelError::data(
                meshes,
                format!(
                    "no mesh for object {name:?}; tried {}",
                    candidates
                        .iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        })
}

/// The object's surface cloud: `points` area-weighted samples, seeded by `seed` and the name.
pub fn object_cloud(mesh: &geom::Mesh, name: &str, points: usize, seed: u64) -> Vec<[f64; 3]> {
    geom::sample_surface(mesh, points, seed ^ name_hash(name)).points
}

/// Which part of a synthesised dataset to read (its `manifest.json` names each object's split).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SplitPart {
    /// The training objects (the default: what `train` learns from).
    #[default]
    Train,
    /// The held-out test objects.
    Test,
    /// Every object.
    All,
}

impl SplitPart {
    fn admits(self, split: &str) -> bool {
        match self {
            SplitPart::Train => split == "train",
            SplitPart::Test => split == "test",
            SplitPart::All => true,
        }
    }
}

/// What to read from a dataset directory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DataSelection {
    /// Objects of this split (synthesised datasets only; plain directories have no split).
    pub part: SplitPart,
    /// Keep the first `ceil(fraction × n)` grasps of each object (data-efficiency studies), in `(0, 1]`.
    pub fraction: f64,
    /// Keep at most this many grasps in all (the first ones, in file and object order).
    pub max_grasps: Option<usize>,
}

impl Default for DataSelection {
    fn default() -> Self {
        DataSelection {
            part: SplitPart::Train,
            fraction: 1.0,
            max_grasps: None,
        }
    }
}

/// Reads the training split of `dir` (see [`load_selection`]), keeping the first `max_grasps` grasps.
pub fn load_dir(
    dir: &Path,
    meshes: Option<&Path>,
    hand: &HandModel,
    cloud_points: usize,
    seed: u64,
    max_grasps: Option<usize>,
) -> Result<Vec<RawObject>> {
    let selection = DataSelection {
        max_grasps,
        ..DataSelection::default()
    };
    load_selection(dir, meshes, hand, cloud_points, seed, &selection)
}

/// The object splits (`name -> "train" | "test"`) of a synthesised dataset's `manifest.json`, if
/// `dir` has one.
pub fn dataset_splits(dir: &Path) -> Result<Option<BTreeMap<String, String>>> {
    let path = dir.join("manifest.json");
    if !path.is_file() {
        return Ok(None);
    }
    let text =
        std::fs::read_to_string(&path).map_err(|e| ModelError::io(&path, "cannot read", e))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| ModelError::data(&path, format!("not JSON: {e}")))?;
    let objects = value
        .get("objects")
        .and_then(|o| o.as_array())
        .ok_or_else(|| ModelError::data(&path, "no `objects` list"))?;
    let mut splits = BTreeMap::new();
    for o in objects {
        let name = o.get("name").and_then(|v| v.as_str());
        let split = o.get("split").and_then(|v| v.as_str());
        match (name, split) {
            (Some(n), Some(s)) => splits.insert(n.to_string(), s.to_string()),
            _ => return Err(ModelError::data(&path, "an object lacks `name` or `split`")),
        };
    }
    Ok(Some(splits))
}

/// What a user should know before training on the synthesised dataset in `dir`: the objects its
/// manifest marks incomplete (a synthesis that was stopped or resumed partly) and those it left
/// out. Empty for a directory without a manifest.
pub fn dataset_warnings(dir: &Path) -> Result<Vec<String>> {
    let path = dir.join("manifest.json");
    if !path.is_file() {
        return Ok(Vec::new());
    }
    let text =
        std::fs::read_to_string(&path).map_err(|e| ModelError::io(&path, "cannot read", e))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| ModelError::data(&path, format!("not JSON: {e}")))?;
    let names = |key: &str, keep: &dyn Fn(&serde_json::Value) -> bool| -> Vec<String> {
        value
            .get(key)
            .and_then(|o| o.as_array())
            .into_iter()
            .flatten()
            .filter(|o| keep(o))
            .filter_map(|o| {
                o.get("name")
                    .or_else(|| o.get(0))
                    .and_then(|n| n.as_str())
                    .map(str::to_string)
            })
            .collect()
    };
    let incomplete = names("objects", &|o| {
        o.get("complete") == Some(&serde_json::Value::Bool(false))
    });
    let skipped = names("skipped", &|_| true);
    let list = |v: &[String]| {
        let shown: Vec<&str> = v.iter().take(4).map(String::as_str).collect();
        format!(
            "{}{}",
            shown.join(", "),
            if v.len() > shown.len() { ", ..." } else { "" }
        )
    };
    let mut out = Vec::new();
    if !incomplete.is_empty() {
        out.push(format!(
            "{}: {} object(s) have fewer grasps than the synthesis aimed for ({}): resume the synthesis to finish them",
            path.display(),
            incomplete.len(),
            list(&incomplete)
        ));
    }
    if !skipped.is_empty() {
        out.push(format!(
            "{}: {} object(s) of the split were left out of the synthesis ({})",
            path.display(),
            skipped.len(),
            list(&skipped)
        ));
    }
    Ok(out)
}

/// The meshes of dataset `dir`: `meshes` when given, else `dir/meshes`, else the shared MultiDex
/// objects.
pub fn meshes_dir(dir: &Path, meshes: Option<&Path>) -> PathBuf {
    match meshes {
        Some(m) => m.to_path_buf(),
        None if dir.join("meshes").is_dir() => dir.join("meshes"),
        None => geom::shared_data_dir()
            .map(|d| d.join("multidex").join("objects"))
            .unwrap_or_else(|| dir.join("meshes")),
    }
}

/// Reads a dataset directory and groups its grasps by object (name order), sampling each object's
/// cloud from `meshes`: by default `dir/meshes`, else the shared MultiDex objects.
///
/// A synthesised dataset (a `manifest.json` beside `grasps.json`, as `gagrasp synth` writes) is read
/// from `grasps.json`, restricted to the objects of `selection.part`; any other directory is read as
/// every grasp JSON file in it (name order), without splits.
pub fn load_selection(
    dir: &Path,
    meshes: Option<&Path>,
    hand: &HandModel,
    cloud_points: usize,
    seed: u64,
    selection: &DataSelection,
) -> Result<Vec<RawObject>> {
    if !dir.is_dir() {
        return Err(ModelError::data(dir, "the data directory does not exist"));
    }
    if !(selection.fraction > 0.0 && selection.fraction <= 1.0) {
        return Err(ModelError::config(
            "fraction",
            format!("{} is not in (0, 1]", selection.fraction),
        ));
    }
    let splits = dataset_splits(dir)?;
    let files: Vec<PathBuf> = if splits.is_some() {
        vec![dir.join("grasps.json")]
    } else {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| ModelError::io(dir, "cannot list", e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "json") && p.is_file())
            .collect();
        files.sort();
        files
    };
    if files.is_empty() {
        return Err(ModelError::data(dir, "no grasp JSON files (*.json)"));
    }
    let mut by_object: BTreeMap<String, GraspSet> = BTreeMap::new();
    for f in &files {
        let file = GraspFile::read(f)?;
        let grasps = file.grasps_for(hand, &f.display().to_string())?;
        for (g, o) in grasps.iter().zip(file.objects) {
            let admitted = match &splits {
                Some(s) => s.get(&o).is_some_and(|split| selection.part.admits(split)),
                None => true,
            };
            if admitted {
                by_object
                    .entry(o)
                    .or_insert_with(|| GraspSet::new(hand.dof()))
                    .push(g)?;
            }
        }
    }
    let mut remaining = selection.max_grasps.unwrap_or(usize::MAX);
    for grasps in by_object.values_mut() {
        let keep = ((selection.fraction * grasps.len() as f64).ceil() as usize).min(remaining);
        grasps.truncate(keep);
        remaining -= keep;
    }
    by_object.retain(|_, g| !g.is_empty());
    if by_object.is_empty() {
        return Err(ModelError::data(
            dir,
            format!(
                "the grasp files hold no grasps of the {:?} split",
                selection.part
            ),
        ));
    }
    let meshes = meshes_dir(dir, meshes);
    by_object
        .into_iter()
        .map(|(name, grasps)| {
            let mesh = geom::load_mesh(find_mesh(&meshes, &name)?)?;
            Ok(RawObject {
                cloud: object_cloud(&mesh, &name, cloud_points, seed),
                name,
                grasps,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unfinished_or_partial_synthesis_is_reported() {
        let dir = std::env::temp_dir().join(format!("model-manifest-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert!(
            dataset_warnings(&dir).unwrap().is_empty(),
            "no manifest, nothing to say"
        );
        let manifest = serde_json::json!({
            "objects": [
                {"name": "a", "split": "train", "complete": true},
                {"name": "b", "split": "train", "complete": false},
            ],
            "skipped": [["c", "mesh missing"]],
        });
        std::fs::write(dir.join("manifest.json"), manifest.to_string()).unwrap();
        let warnings = dataset_warnings(&dir).unwrap();
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        assert!(warnings[0].contains("1 object(s)") && warnings[0].contains("(b)"));
        assert!(warnings[1].contains("left out") && warnings[1].contains("(c)"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
