//! Library errors as Python exceptions, and the boundary every call crosses: a missing or
//! unreadable file becomes the matching `OSError` subclass (`FileNotFoundError`,
//! `PermissionError`, ...), a bad value, shape or file content `gagrasp.InvalidInputError` (a
//! `ValueError`), anything else `gagrasp.GagraspError`; a panic is caught and raised as a
//! `GagraspError` too, never an abort. Messages are the command line's, with each `--flag` named
//! as the keyword argument it is here (`--guidance-clip` reads `guidance_clip`).

use pyo3::exceptions::{
    PyFileExistsError, PyFileNotFoundError, PyIsADirectoryError, PyNotADirectoryError, PyOSError,
    PyPermissionError,
};
use pyo3::prelude::*;
use std::io::ErrorKind;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// What kind of fault an error is, for the exception it becomes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// A file could not be read or written, for this reason.
    Os(ErrorKind),
    /// A value, shape or file content the library refuses.
    Invalid,
    /// Anything else (a tensor operation failed, a bug).
    Internal,
}

/// An error the binding can raise: its fault and its message.
pub trait Classify: std::fmt::Display {
    fn fault(&self) -> Fault;
}

fn io_fault(e: &std::io::Error) -> Fault {
    Fault::Os(e.kind())
}

impl Classify for geom::GeomError {
    fn fault(&self) -> Fault {
        match self {
            geom::GeomError::Io { source, .. } => io_fault(source),
            geom::GeomError::Output { kind, .. } if *kind != ErrorKind::InvalidInput => {
                Fault::Os(*kind)
            }
            _ => Fault::Invalid,
        }
    }
}

impl Classify for hand::HandError {
    fn fault(&self) -> Fault {
        match self {
            hand::HandError::Io { source, .. } => io_fault(source),
            hand::HandError::Geom(e) => e.fault(),
            _ => Fault::Invalid,
        }
    }
}

impl Classify for model::ModelError {
    fn fault(&self) -> Fault {
        use model::ModelError as E;
        match self {
            E::Io { source, .. } => io_fault(source),
            E::Hand(e) => e.fault(),
            E::Geom(e) => e.fault(),
            E::Tensor(_) => Fault::Internal,
            E::Data { .. }
            | E::Checkpoint { .. }
            | E::Config { .. }
            | E::Shape { .. }
            | E::NonFinite { .. }
            | E::Guidance(_)
            | E::Polish(_) => Fault::Invalid,
        }
    }
}

impl Classify for sim::SimError {
    fn fault(&self) -> Fault {
        use sim::SimError as E;
        match self {
            E::Io { .. } => Fault::Os(ErrorKind::Other),
            E::Mesh { source, .. } => source.fault(),
            E::Hand(e) => e.fault(),
            _ => Fault::Invalid,
        }
    }
}

impl Classify for diffphys::DiffPhysError {
    fn fault(&self) -> Fault {
        use diffphys::DiffPhysError as E;
        match self {
            E::Geom(e) => e.fault(),
            E::Hand(e) => e.fault(),
            E::Io { .. } => Fault::Os(ErrorKind::Other),
            _ => Fault::Invalid,
        }
    }
}

/// A fault and its message, made without the GIL and raised once it is held again.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    fault: Fault,
    message: String,
}

impl<E: Classify> From<E> for Failure {
    fn from(err: E) -> Self {
        Failure {
            fault: err.fault(),
            message: python_names(&err.to_string()),
        }
    }
}

impl Failure {
    /// A value, shape or file content refused by the binding itself.
    pub fn invalid(message: impl Into<String>) -> Self {
        Failure {
            fault: Fault::Invalid,
            message: message.into(),
        }
    }

    /// The exception: an `OSError` subclass by the I/O error's kind, `InvalidInputError` or
    /// `GagraspError`.
    pub fn into_py(self, py: Python<'_>) -> PyErr {
        match self.fault {
            Fault::Os(kind) => os_error(kind, self.message),
            Fault::Invalid => gagrasp_error(py, "InvalidInputError", self.message),
            Fault::Internal => gagrasp_error(py, "GagraspError", self.message),
        }
    }
}

/// The binding's result type inside a call.
pub type Outcome<T> = Result<T, Failure>;

/// An exception class defined in Python (`gagrasp/_errors.py`), raised with `message`.
fn gagrasp_error(py: Python<'_>, class: &str, message: String) -> PyErr {
    let raised = py
        .import("gagrasp._errors")
        .and_then(|m| m.getattr(class))
        .and_then(|c| c.call1((message.clone(),)));
    match raised {
        Ok(value) => PyErr::from_value(value),
        Err(_) => pyo3::exceptions::PyRuntimeError::new_err(message),
    }
}

/// The `OSError` subclass of `kind` with `message`.
fn os_error(kind: ErrorKind, message: String) -> PyErr {
    match kind {
        ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
        ErrorKind::AlreadyExists => PyFileExistsError::new_err(message),
        ErrorKind::IsADirectory => PyIsADirectoryError::new_err(message),
        ErrorKind::NotADirectory => PyNotADirectoryError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// `text` with each command-line flag `--some-flag` written as the keyword `some_flag`.
fn python_names(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find("--") {
        let (before, flag) = rest.split_at(at);
        out.push_str(before);
        let name_len = flag[2..]
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
            .unwrap_or(flag.len() - 2);
        let name = &flag[2..2 + name_len];
        let starts_word = before.chars().last().is_none_or(|c| !c.is_alphanumeric());
        if starts_word && name.starts_with(|c: char| c.is_ascii_lowercase()) {
            out.push_str(&name.replace('-', "_"));
        } else {
            out.push_str(&flag[..2 + name_len]);
        }
        rest = &flag[2 + name_len..];
    }
    out.push_str(rest);
    out
}

/// Runs `work` without the GIL (other Python threads run meanwhile), a panic caught as a
/// `GagraspError`.
pub fn detached<T: Send>(py: Python<'_>, work: impl FnOnce() -> Outcome<T> + Send) -> PyResult<T> {
    py.detach(|| catch_unwind(AssertUnwindSafe(work)).unwrap_or_else(|p| Err(panicked(p))))
        .map_err(|f| f.into_py(py))
}

/// Runs `work` with the GIL (it handles Python objects), a panic caught as a `GagraspError`.
pub fn guarded<T>(py: Python<'_>, work: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(work)).unwrap_or_else(|p| Err(panicked(p).into_py(py)))
}

fn panicked(panic: Box<dyn std::any::Any + Send>) -> Failure {
    let what = panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "unknown panic".into());
    Failure {
        fault: Fault::Internal,
        message: format!("internal error (a bug in gagrasp, please report it): {what}"),
    }
}
