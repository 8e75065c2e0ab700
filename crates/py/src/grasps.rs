//! Grasp files and hand geometry: `load_grasps`, `save_grasps` (the project's JSON, NPZ, MultiDex
//! `.pt`) and `hand_points` (the ShadowHand's surface after forward kinematics, for plotting).

use crate::errors::{detached, guarded, Outcome};
use crate::inputs::{existing_path, output_path, path_or_array, Input};
use crate::outputs::{grasp_array, point_array};
use hand::io::{read_grasp_file, write_grasp_file};
use hand::{GraspSet, HandModel};
use numpy::{PyArray2, PyArray3};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyString;
use std::path::Path;

/// The object name of grasps saved without one.
const UNNAMED_OBJECT: &str = "object";

/// The grasps of `input` (a grasp file, read strictly, or an array) in `hand`'s joint order.
pub fn grasp_set(input: Input, what: &str, hand: &HandModel) -> Outcome<GraspSet> {
    match input {
        Input::Path(path) => read_file(&path, hand),
        Input::Array(array) => array.grasps(what, hand.dof()),
    }
}

fn read_file(path: &Path, hand: &HandModel) -> Outcome<GraspSet> {
    let file = read_grasp_file(path, hand)?;
    Ok(file.grasps_for(hand, &path.display().to_string())?)
}

/// Reads a grasp file (.json, .npz or MultiDex .pt, by its extension) as an `(n, 33)` float64
/// array, joints in the ShadowHand's order (`Model.joint_names`) whatever the file's order.
#[pyfunction]
pub fn load_grasps<'py>(
    py: Python<'py>,
    path: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    guarded(py, || {
        let path = existing_path(path, "path")?;
        let set = detached(py, move || read_file(&path, &*crate::shadowhand::get()?))?;
        grasp_array(py, &set)
    })
}

/// Writes `grasps` (an `(n, 33)` array) to `path` in the format of its extension (.json, .npz, or
/// MultiDex .pt, which stores float32), atomically. `objects` names each grasp's object: one
/// name for all, a sequence of `n` names, or None ("object").
#[pyfunction]
#[pyo3(signature = (path, grasps, objects=None))]
pub fn save_grasps<'py>(
    py: Python<'py>,
    path: &Bound<'py, PyAny>,
    grasps: &Bound<'py, PyAny>,
    objects: Option<&Bound<'py, PyAny>>,
) -> PyResult<()> {
    guarded(py, || {
        let path = output_path(path, "path")?;
        let array = crate::inputs::array(grasps, "grasps")?;
        let names = object_names(objects)?;
        detached(py, move || {
            geom::check_output_path(&path)?;
            let hand = crate::shadowhand::get()?;
            let set = array.grasps("grasps", hand.dof())?;
            let names = match names {
                ObjectNames::All(name) => vec![name; set.len()],
                ObjectNames::Each(names) => names,
            };
            Ok(write_grasp_file(&path, &hand, &set, &names)?)
        })
    })
}

/// The objects of saved grasps.
enum ObjectNames {
    /// One name for every grasp.
    All(String),
    /// A name per grasp.
    Each(Vec<String>),
}

/// `objects` as names: None, one string, or a sequence of strings.
fn object_names(objects: Option<&Bound<'_, PyAny>>) -> PyResult<ObjectNames> {
    let Some(objects) = objects.filter(|o| !o.is_none()) else {
        return Ok(ObjectNames::All(UNNAMED_OBJECT.into()));
    };
    if objects.is_instance_of::<PyString>() {
        return Ok(ObjectNames::All(objects.extract()?));
    }
    objects
        .extract::<Vec<String>>()
        .map(ObjectNames::Each)
        .map_err(|e| {
            PyTypeError::new_err(format!(
                "objects: expected a name or a sequence of names ({e})"
            ))
        })
}

/// The built-in ShadowHand's surface points (the samples on its links' visual geometry) for
/// each grasp of `grasps` (an `(n, 33)` array or a grasp file), after forward kinematics, in the
/// object frame: an `(n, P, 3)` float64 array, for plotting.
#[pyfunction]
pub fn hand_points<'py>(
    py: Python<'py>,
    grasps: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    guarded(py, || {
        let input = path_or_array(grasps, "grasps")?;
        let (n, points) = detached(py, move || {
            let hand = crate::shadowhand::get()?;
            let set = grasp_set(input, "grasps", &hand)?;
            let surface = hand.surface_points_batch(set.as_flat())?;
            Ok((set.len(), surface.points))
        })?;
        point_array(py, n, &points)
    })
}
