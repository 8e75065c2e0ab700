//! The crate's error type: every fault names its input (file, object, grasp index) and what is wrong.

use std::path::PathBuf;

/// Errors of the evaluator. Per-grasp faults are also recorded in the report instead of aborting a batch.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A file could not be read or written.
    #[error("{path}: {action}: {message}")]
    Io {
        path: PathBuf,
        action: &'static str,
        message: String,
    },
    /// The object mesh could not be loaded or validated.
    #[error("object {object}: {source}")]
    Mesh {
        object: String,
        #[source]
        source: geom::GeomError,
    },
    /// The convex decomposition of an object mesh produced no usable convex part.
    #[error("object {object}: convex decomposition failed: {reason}")]
    Decomposition { object: String, reason: String },
    /// The hand model could not be built or evaluated.
    #[error("hand: {0}")]
    Hand(#[from] hand::HandError),
    /// The grasp file is unreadable or malformed as a whole.
    #[error("{path}: {message}")]
    GraspFile { path: PathBuf, message: String },
    /// One grasp is invalid (wrong length, NaN, joints far outside the limits).
    #[error("grasp {index}: {message}")]
    Grasp { index: usize, message: String },
    /// Not one grasp could be evaluated (the count and the first reasons).
    #[error("no grasp could be evaluated: {0}")]
    NothingScored(String),
    /// An argument outside its domain.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, SimError>;
