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

/// Refuses an output path that names no file or a directory, or whose directory is missing, a file
/// or not writable. Commands check their outputs with it before any work, so that a run never
/// ends in an output it cannot write and none is written when one cannot be.
pub fn check_output_path(path: &Path) -> anyhow::Result<()> {
    if path.file_name().is_none() {
        bail!("output path {} names no file", path.display());
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if dir.exists() && !dir.is_dir() {
        bail!(
            "cannot write {}: {} is a file, not a directory",
            path.display(),
            dir.display()
        );
    }
    if !dir.is_dir() {
        bail!(
            "cannot write {}: directory {} does not exist",
            path.display(),
            dir.display()
        );
    }
    if path.is_dir() {
        bail!("cannot write {}: it is a directory", path.display());
    }
    let probe = dir.join(format!(".gagrasp-write-check-{}", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => bail!(
            "cannot write {}: directory {} is not writable ({e})",
            path.display(),
            dir.display()
        ),
    }
}
