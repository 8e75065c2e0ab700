//! The crate's error type: each fault names its input (file path or description) and what is wrong.

use std::path::PathBuf;

/// Errors from parsing hand descriptions, evaluating kinematics and reading or writing grasp files.
#[derive(Debug, thiserror::Error)]
pub enum HandError {
    /// A file could not be read or written.
    #[error("{path}: {action}: {source}")]
    Io {
        path: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// The URDF is not well-formed XML.
    #[error("{source_name}: invalid XML: {message}")]
    Xml {
        source_name: String,
        message: String,
    },
    /// The URDF is well-formed XML but not a valid robot description (missing attribute, bad number,
    /// unknown joint type, cycle, several roots, dangling link reference, missing mesh file...).
    #[error("{source_name}: {message}")]
    Urdf {
        source_name: String,
        message: String,
    },
    /// A mesh referenced by a URDF failed to load or validate.
    #[error(transparent)]
    Geom(#[from] geom::GeomError),
    /// An array has the wrong length or shape.
    #[error("{source_name}: expected {expected}, found {found}")]
    Shape {
        source_name: String,
        expected: String,
        found: String,
    },
    /// A joint name is not one of the hand's joints.
    #[error("{source_name}: unknown joint name {name:?} (the hand's joints are {known})")]
    UnknownJoint {
        source_name: String,
        name: String,
        known: String,
    },
    /// A value is NaN or infinite.
    #[error("{source_name}: non-finite value at {location}")]
    NonFinite {
        source_name: String,
        location: String,
    },
    /// A grasp or tensor file is malformed (bad magic, truncated, unexpected pickle content...).
    #[error("{source_name}: malformed {format}: {message}")]
    Format {
        source_name: String,
        format: &'static str,
        message: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, HandError>;

impl HandError {
    pub(crate) fn io(
        path: impl Into<PathBuf>,
        action: &'static str,
        source: std::io::Error,
    ) -> Self {
        HandError::Io {
            path: path.into(),
            action,
            source,
        }
    }

    pub(crate) fn urdf(source_name: &str, message: impl Into<String>) -> Self {
        HandError::Urdf {
            source_name: source_name.to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn format(
        source_name: impl Into<String>,
        format: &'static str,
        message: impl Into<String>,
    ) -> Self {
        HandError::Format {
            source_name: source_name.into(),
            format,
            message: message.into(),
        }
    }

    pub(crate) fn shape(
        source_name: impl Into<String>,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> Self {
        HandError::Shape {
            source_name: source_name.into(),
            expected: expected.into(),
            found: found.into(),
        }
    }
}
