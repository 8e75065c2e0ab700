//! Writing output files: the binary refuses to invent output directories (a mistyped path is an
//! error, not a new folder, [`geom::check_output_path`]), then writes through
//! [`geom::write_atomic`] (temporary sibling file + rename), so a crash or a full disk never
//! leaves a half-written file under the requested name.

use std::path::Path;

/// Writes `bytes` to `path` atomically; the directory must already exist.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    geom::check_output_path(path)?;
    Ok(geom::write_atomic(path, bytes)?)
}
