//! The crate's typed errors: every bad input (missing data, wrong shapes, corrupt checkpoint, NaN)
//! ends here, never in a panic.

use std::path::PathBuf;

/// Errors of the model crate.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A file or directory could not be read or written.
    #[error("{path}: {action}: {source}")]
    Io {
        path: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// The training data directory is missing, empty or inconsistent.
    #[error("{path}: {message}")]
    Data { path: PathBuf, message: String },
    /// A checkpoint file is missing, corrupt, or holds a tensor of the wrong shape.
    #[error("checkpoint {path}: {message}")]
    Checkpoint { path: PathBuf, message: String },
    /// A configuration value is out of range.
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
    /// The physics guidance failed.
    #[error("guidance: {0}")]
    Guidance(String),
    /// A tensor operation failed.
    #[error("tensor: {0}")]
    Tensor(#[from] candle_core::Error),
    /// The hand model or a grasp file failed.
    #[error(transparent)]
    Hand(#[from] hand::HandError),
    /// A mesh failed to load or validate.
    #[error(transparent)]
    Geom(#[from] geom::GeomError),
    /// The post-sampling polish failed (boxed: the synthesis error is large).
    #[error("polish: {0}")]
    Polish(Box<synth::SynthError>),
}

impl From<synth::SynthError> for ModelError {
    fn from(e: synth::SynthError) -> Self {
        ModelError::Polish(Box::new(e))
    }
}

impl ModelError {
    pub(crate) fn io(
        path: impl Into<PathBuf>,
        action: &'static str,
        source: std::io::Error,
    ) -> Self {
        ModelError::Io {
            path: path.into(),
            action,
            source,
        }
    }

    pub(crate) fn config(what: impl Into<String>, message: impl Into<String>) -> Self {
        ModelError::Config {
            what: what.into(),
            message: message.into(),
        }
    }

    pub(crate) fn data(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        ModelError::Data {
            path: path.into(),
            message: message.into(),
        }
    }

    pub(crate) fn checkpoint(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        ModelError::Checkpoint {
            path: path.into(),
            message: message.into(),
        }
    }

    pub(crate) fn shape(
        what: impl Into<String>,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> Self {
        ModelError::Shape {
            what: what.into(),
            expected: expected.into(),
            found: found.into(),
        }
    }
}

/// The crate's result type.
pub type Result<T, E = ModelError> = std::result::Result<T, E>;
