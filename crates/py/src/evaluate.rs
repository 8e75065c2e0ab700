//! `gagrasp.evaluate`: the physics success test of `gagrasp eval`, its JSON report as a dict.

use crate::errors::{detached, guarded, Failure};
use crate::inputs::{existing_path, path_or_array, Input};
use crate::options::{count, pick, real, Options};
use crate::outputs::from_json;
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sim::grasp_input::GraspInput;
use sim::job::{evaluate_input, load_hand, run_eval, EvalJob};
use sim::{Engine, Protocol};
use std::ffi::CString;

/// The keyword options, `gagrasp eval`'s flags with underscores.
const NAMES: [&str; 6] = [
    "engine",
    "objects",
    "steps",
    "max_penetration_mm",
    "hand",
    "cache_dir",
];

/// Scores `grasps` (an `(n, 33)` array, or a grasp file .json/.npz/.npy/.pt) on the object `mesh`
/// (STL/OBJ/PLY, the grasps' object frame) under `protocol` ("isaac" or "strict"): six pushes,
/// success, clean success, diversity, penetration, contacts. Returns the report `gagrasp eval
/// --json` writes, as a dict. Options: `objects` (a MultiDex objects folder for files that name
/// their objects), `steps` (per push), `max_penetration_mm` (the clean bound), `hand` (a URDF
/// file), `cache_dir` (convex decompositions), `engine` ("rapier", or "mujoco" in a module built
/// with the `mujoco` feature); defaults as `gagrasp eval`'s.
#[pyfunction]
#[pyo3(signature = (grasps, mesh=None, protocol="strict", **opts))]
pub fn evaluate<'py>(
    py: Python<'py>,
    grasps: &Bound<'py, PyAny>,
    mesh: Option<&Bound<'py, PyAny>>,
    protocol: &str,
    opts: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    guarded(py, || {
        let protocol = pick("protocol", protocol, &Protocol::ALL, Protocol::name)
            .map_err(|f| f.into_py(py))?;
        let options = Options::new("evaluate", opts, &NAMES)?;
        let input = path_or_array(grasps, "grasps")?;
        let label = match &input {
            Input::Path(p) => p.clone(),
            Input::Array(_) => "grasps".into(),
        };
        let mut job = EvalJob::new(label, protocol);
        job.object = mesh.map(|m| existing_path(m, "mesh")).transpose()?;
        if let Some(v) = options.get("engine") {
            let name: String = v.extract()?;
            job.engine =
                pick("engine", &name, &Engine::ALL, Engine::name).map_err(|f| f.into_py(py))?;
            job.engine
                .check_available()
                .map_err(|e| Failure::from(e).into_py(py))?;
        }
        if let Some(v) = options.get("objects") {
            job.objects = Some(existing_path(v, "objects")?);
        }
        if let Some(v) = options.get("steps") {
            job.steps = count("steps", v)?;
        }
        if let Some(v) = options.get("max_penetration_mm") {
            job.max_penetration_mm = real("max_penetration_mm", v)?;
        }
        if let Some(v) = options.get("hand") {
            job.hand = Some(existing_path(v, "hand")?);
        }
        if let Some(v) = options.get("cache_dir") {
            job.cache_dir = Some(crate::inputs::output_path(v, "cache_dir")?);
        }
        let report = detached(py, move || match input {
            Input::Path(_) => Ok(run_eval(&job)?),
            Input::Array(array) => {
                let hand = load_hand(job.hand.as_deref())?;
                let set = array.grasps("grasps", hand.dof())?;
                let input = GraspInput {
                    grasps: set.iter().map(<[f64]>::to_vec).collect(),
                    objects: vec![None; set.len()],
                };
                Ok(evaluate_input(&job, hand, input)?)
            }
        })?;
        if let Some(summary) = report.error_summary() {
            let text = CString::new(summary.replace('\0', " "))?;
            PyErr::warn(py, &py.get_type::<PyUserWarning>(), &text, 1)?;
        }
        from_json(py, &report.to_json())
    })
}
