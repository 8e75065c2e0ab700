//! The crate's error type: every fault names its input (mesh, grasp index, image size, file) and what is wrong.

/// Errors from building scenes, rendering, encoding images and writing viewer pages.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// A mesh could not be built, or a file could not be written.
    #[error(transparent)]
    Geom(#[from] geom::GeomError),
    /// The hand model could not triangulate or pose its links.
    #[error(transparent)]
    Hand(#[from] hand::HandError),
    /// One grasp cannot be posed (wrong length, non-finite value).
    #[error("grasp {index}: {message}")]
    Grasp { index: usize, message: String },
    /// A scene mesh refers to a vertex that does not exist or holds a non-finite coordinate.
    #[error("scene mesh {name:?}: {message}")]
    SceneMesh { name: String, message: String },
    /// An argument outside its domain (zero image size, tiles of different sizes, ...).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// PNG encoding or decoding failed.
    #[error("PNG {action}: {message}")]
    Png {
        action: &'static str,
        message: String,
    },
}

impl VizError {
    pub(crate) fn invalid(message: impl Into<String>) -> Self {
        VizError::InvalidArgument(message.into())
    }
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, VizError>;
