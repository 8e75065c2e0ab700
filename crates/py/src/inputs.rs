//! What the functions take: a path (`str` or `os.PathLike`) or an array-like of numbers. Arrays are
//! checked here, before any work: their dtype (numbers only), their shape and that every value is
//! finite, each error naming the argument.

use crate::errors::Failure;
use hand::GraspSet;
use numpy::{PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyString;
use std::path::PathBuf;

/// A path or the values of an array.
pub enum Input {
    Path(PathBuf),
    Array(Array),
}

/// A float64 array's shape and its values in C order.
pub struct Array {
    pub shape: Vec<usize>,
    pub values: Vec<f64>,
}

/// `obj` as a path, or `None` when it is neither `str` nor `os.PathLike`.
fn as_path(obj: &Bound<'_, PyAny>) -> PyResult<Option<PathBuf>> {
    if obj.is_instance_of::<PyString>() || obj.hasattr("__fspath__")? {
        let os = obj.py().import("os")?;
        return Ok(Some(os.call_method1("fspath", (obj,))?.extract()?));
    }
    Ok(None)
}

/// `obj` as a path that must exist (`FileNotFoundError` naming `what` otherwise).
pub fn existing_path(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<PathBuf> {
    match as_path(obj)? {
        Some(path) => exists(path, what),
        None => Err(PyTypeError::new_err(format!(
            "{what}: expected a path (str or os.PathLike), got {}",
            type_name(obj)
        ))),
    }
}

/// `obj` as an output path (`str` or `os.PathLike`).
pub fn output_path(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<PathBuf> {
    as_path(obj)?.ok_or_else(|| {
        PyTypeError::new_err(format!(
            "{what}: expected a path (str or os.PathLike), got {}",
            type_name(obj)
        ))
    })
}

fn exists(path: PathBuf, what: &str) -> PyResult<PathBuf> {
    if path.exists() {
        Ok(path)
    } else {
        Err(PyFileNotFoundError::new_err(format!(
            "{what}: {} does not exist",
            path.display()
        )))
    }
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "an object".into(), |n| n.to_string())
}

/// `obj` as an existing path or as an array of numbers.
pub fn path_or_array(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Input> {
    match as_path(obj)? {
        Some(path) => Ok(Input::Path(exists(path, what)?)),
        None => Ok(Input::Array(array(obj, what)?)),
    }
}

/// `obj` as a float64 array: anything `numpy.asarray` takes whose dtype is a real number
/// (integer or float); booleans, strings, objects and complex numbers are a `TypeError`.
pub fn array(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Array> {
    let np = obj.py().import("numpy")?;
    let raw = np
        .call_method1("asarray", (obj,))
        .map_err(|e| PyTypeError::new_err(format!("{what}: not an array of numbers ({e})")))?;
    let kind: String = raw.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "i" | "u" | "f") {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected numbers, got an array of dtype {}",
            raw.getattr("dtype")?.str()?
        )));
    }
    let floats = raw.call_method1("astype", ("float64",))?;
    let view: PyReadonlyArrayDyn<'_, f64> = floats.extract()?;
    Ok(Array {
        shape: view.shape().to_vec(),
        values: view.as_array().iter().copied().collect(),
    })
}

/// The shape as Python writes it: `(4, 33)`.
pub fn shape_text(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

impl Array {
    /// The rows of a `(n, width)` array with `n >= 1`, every value finite; `layout` describes a
    /// row in the error.
    pub fn rows(&self, what: &str, width: usize, layout: &str) -> Result<usize, Failure> {
        match self.shape[..] {
            [n, w] if w == width && n > 0 => {}
            [0, w] if w == width => {
                return Err(Failure::invalid(format!(
                    "{what}: the array is empty (shape {})",
                    shape_text(&self.shape)
                )))
            }
            _ => {
                return Err(Failure::invalid(format!(
                    "{what}: expected shape (n, {width}) ({layout}), got {}",
                    shape_text(&self.shape)
                )))
            }
        }
        if let Some(i) = self.values.iter().position(|v| !v.is_finite()) {
            return Err(Failure::invalid(format!(
                "{what}: row {}, column {} is {} (every value must be finite)",
                i / width,
                i % width,
                self.values[i]
            )));
        }
        Ok(self.shape[0])
    }

    /// The rows as grasps `[t 3, r6 6, q dof]` of a hand with `dof` joints.
    pub fn grasps(self, what: &str, dof: usize) -> Result<GraspSet, Failure> {
        let layout = format!("[t 3, r6 6, q {dof}] per grasp, metres and radians");
        self.rows(what, 9 + dof, &layout)?;
        Ok(GraspSet::from_flat(dof, self.values)?)
    }

    /// The rows as points `(x, y, z)`.
    pub fn points(&self, what: &str) -> Result<Vec<[f64; 3]>, Failure> {
        self.rows(what, 3, "x, y, z per point, metres")?;
        Ok(self
            .values
            .chunks_exact(3)
            .map(|p| [p[0], p[1], p[2]])
            .collect())
    }
}
