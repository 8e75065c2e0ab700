//! The crate's error type: every fault names its input (file, grasp index, config field) and what is wrong.

use std::path::PathBuf;

/// Errors from building an object field, evaluating L_phys, refining grasps and the refine command.
#[derive(Debug, thiserror::Error)]
pub enum DiffPhysError {
    /// Loading or querying the object mesh failed.
    #[error(transparent)]
    Geom(#[from] geom::GeomError),
    /// The hand model rejected a grasp or a point set.
    #[error(transparent)]
    Hand(#[from] hand::HandError),
    /// A configuration value is out of its valid range.
    #[error("invalid {field}: {message}")]
    Config {
        field: &'static str,
        message: String,
    },
    /// A grasp has the wrong length or a non-finite value.
    #[error("grasp {index}: {message}")]
    Grasp { index: usize, message: String },
    /// A file could not be read or written.
    #[error("{path}: {action}: {message}")]
    Io {
        path: PathBuf,
        action: &'static str,
        message: String,
    },
    /// A grasp file is not in the expected JSON layout.
    #[error("{path}: malformed grasp file: {message}")]
    GraspFile { path: PathBuf, message: String },
}

impl DiffPhysError {
    pub(crate) fn config(field: &'static str, message: impl Into<String>) -> Self {
        DiffPhysError::Config {
            field,
            message: message.into(),
        }
    }

    pub(crate) fn grasp(index: usize, message: impl Into<String>) -> Self {
        DiffPhysError::Grasp {
            index,
            message: message.into(),
        }
    }
}

/// `Result` with [`DiffPhysError`].
pub type Result<T> = std::result::Result<T, DiffPhysError>;
