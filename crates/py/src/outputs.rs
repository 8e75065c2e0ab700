//! What the functions return: float64 numpy arrays and plain Python objects.

use hand::GraspSet;
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray2, PyArray3};
use pyo3::prelude::*;

/// Grasps as an `(n, 9 + dof)` array.
pub fn grasp_array<'py>(py: Python<'py>, grasps: &GraspSet) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let shape = (grasps.len(), grasps.width());
    let values = Array2::from_shape_vec(shape, grasps.as_flat().to_vec())
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(values.into_pyarray(py))
}

/// Points of each of `n` items as an `(n, p, 3)` array.
pub fn point_array<'py>(
    py: Python<'py>,
    n: usize,
    points: &[[f64; 3]],
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let p = points.len().checked_div(n).unwrap_or(0);
    let flat = points.iter().flatten().copied().collect();
    let values = Array3::from_shape_vec((n, p, 3), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(values.into_pyarray(py))
}

/// A JSON text as the Python object `json.loads` makes of it.
pub fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}
