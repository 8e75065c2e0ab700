//! The crate's error type: every fault names the file (or the mesh's name) and what is wrong.

use std::path::PathBuf;

/// Errors from loading, validating and querying geometry.
#[derive(Debug, thiserror::Error)]
pub enum GeomError {
    /// The file could not be opened, read or written.
    #[error("{path}: {action}: {source}")]
    Io {
        path: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// Another live process holds the directory's lock.
    #[error("{path}: in use by another {kind} (process {pid}, {lock}); wait for it or write into another directory")]
    InUse {
        path: PathBuf,
        kind: String,
        pid: u32,
        lock: PathBuf,
    },
    /// The file's extension names no supported mesh format.
    #[error("{path}: unsupported mesh format {extension:?} (expected .stl, .obj or .ply)")]
    UnsupportedFormat { path: PathBuf, extension: String },
    /// The file is not a well-formed file of its format.
    #[error("{path}: malformed {format} file: {message}")]
    Malformed {
        path: PathBuf,
        format: &'static str,
        message: String,
    },
    /// The mesh has no vertices or no triangles.
    #[error("{name}: empty mesh ({vertices} vertices, {triangles} triangles)")]
    Empty {
        name: String,
        vertices: usize,
        triangles: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("{name}: vertex {index} is not finite: {value:?}")]
    NonFinite {
        name: String,
        index: usize,
        value: [f64; 3],
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("{name}: triangle {triangle} refers to vertex {vertex}, but there are only {vertex_count} vertices")]
    IndexOutOfRange {
        name: String,
        triangle: usize,
        vertex: usize,
        vertex_count: usize,
    },
    /// Triangles with zero area or a repeated vertex (rejected under the strict policy, or when all are).
    #[error("{name}: {count} of {total} triangles are degenerate (zero area or repeated vertex), first at index {first}")]
    Degenerate {
        name: String,
        count: usize,
        total: usize,
        first: usize,
    },
    /// The bounding box is far larger than any graspable object: the file is probably in millimetres.
    #[error("{name}: largest extent {extent:.3} m exceeds {limit} m; the mesh is probably in millimetres (scale it by 0.001, e.g. with --scale 0.001)")]
    AbsurdExtent {
        name: String,
        extent: f64,
        limit: f64,
    },
    /// An argument outside its domain (e.g. zero grid resolution, k larger than the point count).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// An output path that cannot be written ([`crate::check_output_path`]).
    #[error("cannot write {path}: {message}")]
    Output {
        path: PathBuf,
        kind: std::io::ErrorKind,
        message: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, GeomError>;

impl GeomError {
    pub(crate) fn io(
        path: impl Into<PathBuf>,
        action: &'static str,
        source: std::io::Error,
    ) -> Self {
        GeomError::Io {
            path: path.into(),
            action,
            source,
        }
    }

    pub(crate) fn malformed(
        path: impl Into<PathBuf>,
        format: &'static str,
        message: impl Into<String>,
    ) -> Self {
        GeomError::Malformed {
            path: path.into(),
            format,
            message: message.into(),
        }
    }
}
