//! The crate's typed errors: every bad input (wrong shapes, NaN, a checkpoint of the wrong kind or
//! shape, an unknown preset) ends here, never in a panic.

use std::path::PathBuf;

/// Errors of the baselines crate.
#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    /// A file or directory could not be read or written.
    #[error("{path}: {action}: {source}")]
    Io {
        path: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// A checkpoint is missing, corrupt, of another kind, or holds a tensor of the wrong shape.
    #[error("checkpoint {path}: {message}")]
    Checkpoint { path: PathBuf, message: String },
    /// A configuration value is out of range or unknown.
    #[error("invalid {what}: {message}")]
    Config { what: String, message: String },
    /// An input has the wrong shape.
    #[error("{what}: expected {expected}, found {found}")]
    Shape {
        what: String,
        expected: String,
        found: String,
    },
    /// A value is NaN or infinite.
    #[error("{what}: non-finite value ({detail})")]
    NonFinite { what: String, detail: String },
    /// A tensor operation failed.
    #[error("tensor: {0}")]
    Tensor(#[from] candle_core::Error),
    /// The model crate (normaliser, DDPM, guidance, GAGrasp sampler) failed.
    #[error(transparent)]
    Model(#[from] model::ModelError),
    /// A geometry routine (FPS, kNN, mesh, atomic write) failed.
    #[error(transparent)]
    Geom(#[from] geom::GeomError),
    /// A grasp batch of the wrong shape.
    #[error(transparent)]
    Hand(#[from] hand::HandError),
}

impl BaselineError {
    pub(crate) fn io(
        path: impl Into<PathBuf>,
        action: &'static str,
        source: std::io::Error,
    ) -> Self {
        BaselineError::Io {
            path: path.into(),
            action,
            source,
        }
    }

    pub(crate) fn checkpoint(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        BaselineError::Checkpoint {
            path: path.into(),
            message: message.into(),
        }
    }

    pub(crate) fn config(what: impl Into<String>, message: impl Into<String>) -> Self {
        BaselineError::Config {
            what: what.into(),
            message: message.into(),
        }
    }

    pub(crate) fn shape(
        what: impl Into<String>,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> Self {
        BaselineError::Shape {
            what: what.into(),
            expected: expected.into(),
            found: found.into(),
        }
    }

    pub(crate) fn non_finite(what: impl Into<String>, detail: impl Into<String>) -> Self {
        BaselineError::NonFinite {
            what: what.into(),
            detail: detail.into(),
        }
    }
}

/// The crate's result type.
pub type Result<T, E = BaselineError> = std::result::Result<T, E>;
