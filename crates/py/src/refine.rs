//! `gagrasp.refine`: `gagrasp refine`'s gradient descent on the physics loss, arrays in and out.

use crate::errors::{detached, guarded};
use crate::grasps::grasp_set;
use crate::inputs::{existing_path, output_path, path_or_array};
use crate::options::count;
use crate::outputs::grasp_array;
use diffphys::job::{refine_set, RefineSettings};
use numpy::PyArray2;
use pyo3::prelude::*;

/// Refines `grasps` (an `(n, 33)` array or a grasp file) on the object `mesh` (STL/OBJ/PLY, the
/// grasps' frame) by `iters` steps of gradient descent on L_phys plus the penetration penalty, and
/// returns the refined `(n, 33)` array. `step` (the step size), `sdf_resolution` and `sdf_cache`
/// (a folder for signed distance grids) are `gagrasp refine`'s options, with its defaults.
#[pyfunction]
#[pyo3(signature = (grasps, mesh, iters=None, *, step=None, sdf_resolution=None, sdf_cache=None))]
pub fn refine<'py>(
    py: Python<'py>,
    grasps: &Bound<'py, PyAny>,
    mesh: &Bound<'py, PyAny>,
    iters: Option<&Bound<'py, PyAny>>,
    step: Option<f64>,
    sdf_resolution: Option<&Bound<'py, PyAny>>,
    sdf_cache: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    guarded(py, || {
        let source = path_or_array(grasps, "grasps")?;
        let mesh = existing_path(mesh, "mesh")?;
        let mut settings = RefineSettings::default();
        if let Some(v) = iters {
            settings.iters = count("iters", v)?;
        }
        if step.is_some() {
            settings.step = step;
        }
        if let Some(v) = sdf_resolution {
            settings.sdf_resolution = count("sdf_resolution", v)?;
        }
        settings.sdf_cache = sdf_cache.map(|c| output_path(c, "sdf_cache")).transpose()?;
        let refined = detached(py, move || {
            let hand = crate::shadowhand::get()?;
            let set = grasp_set(source, "grasps", &hand)?;
            let mesh = geom::load_mesh(&mesh)?;
            Ok(refine_set(&hand, &set, &mesh, &settings)?)
        })?;
        grasp_array(py, &refined.grasps)
    })
}
