//! Writing output files: the binary refuses to invent output directories (a mistyped path is an
//! error, not a new folder), then writes through [`geom::write_atomic`] (temporary sibling file +
//! rename), so a crash or a full disk never leaves a half-written file under the requested name.

use anyhow::bail;
use std::path::Path;

/// Writes `bytes` to `path` atomically; the directory must already exist.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    check_output_path(path)?;
    Ok(geom::write_atomic(path, bytes)?)
}

/// Refuses an output path that names no file or whose directory does not exist (checked before any
/// work by commands that write several files, so that none is written when one cannot be).
pub fn check_output_path(path: &Path) -> anyhow::Result<()> {
    if path.file_name().is_none() {
        bail!("output path {} names no file", path.display());
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        bail!(
            "cannot write {}: directory {} does not exist",
            path.display(),
            dir.display()
        );
    }
    Ok(())
}
