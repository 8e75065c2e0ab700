//! The crate's error type: every fault names its input (file, object, grasp) and what is wrong.

use std::path::PathBuf;

/// Errors of grasp synthesis.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// A file could not be read or written.
    #[error("{path}: {action}: {message}")]
    Io {
        path: PathBuf,
        action: &'static str,
        message: String,
    },
    /// The split file is missing, unreadable or malformed.
    #[error("split file {path}: {message}")]
    Split { path: PathBuf, message: String },
    /// An object's mesh is missing or invalid.
    #[error("object {object} ({path}): {message}")]
    Object {
        object: String,
        path: PathBuf,
        message: String,
    },
    /// A chunk file of a previous run is unreadable or does not belong to this job.
    #[error("chunk file {path}: {message}")]
    Chunk { path: PathBuf, message: String },
    /// A value that must be finite is not.
    #[error("{what}: non-finite value at {location}")]
    NonFinite { what: String, location: String },
    /// The hand model could not be built or evaluated.
    #[error("hand: {0}")]
    Hand(#[from] hand::HandError),
    /// Geometry (mesh, SDF) failed.
    #[error("geometry: {0}")]
    Geom(#[from] geom::GeomError),
    /// The simulator failed.
    #[error("simulation: {0}")]
    Sim(#[from] sim::SimError),
    /// An argument outside its domain.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
}

impl SynthError {
    pub(crate) fn io(path: impl Into<PathBuf>, action: &'static str, e: impl ToString) -> Self {
        SynthError::Io {
            path: path.into(),
            action,
            message: e.to_string(),
        }
    }
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, SynthError>;
