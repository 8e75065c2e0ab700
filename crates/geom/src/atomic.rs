//! Atomic file writes: write a sibling temporary file, then rename it over the target; and the
//! check a program makes of an output path before any work ([`check_output_path`]).

use std::fs;
use std::io::{ErrorKind, Write};
use std::path::Path;

use crate::error::{GeomError, Result};

/// The sibling temporary file of `path`: `path.<pid>.tmp` in the same directory.
fn temporary(path: &Path) -> std::path::PathBuf {
    let mut tmp_name = path.as_os_str().to_owned();
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    std::path::PathBuf::from(tmp_name)
}

/// Writes `bytes` to the temporary sibling of `path`, flushed to disk, creating the directory.
fn write_temporary(path: &Path, bytes: &[u8]) -> Result<std::path::PathBuf> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(|e| GeomError::io(dir, "cannot create directory", e))?;
    }
    let tmp = temporary(path);
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    result.map(|_| tmp.clone()).map_err(|e| {
        let _ = fs::remove_file(&tmp);
        GeomError::io(path, "cannot write", e)
    })
}

/// Refuses an output path that names no file or a directory, or whose directory is missing, a
/// file or not writable ([`GeomError::Output`], with the reason's [`std::io::ErrorKind`]). A
/// mistyped path is an error, not a new folder: programs check their outputs with this before
/// any work, so a run never ends in an output it cannot write.
pub fn check_output_path(path: &Path) -> Result<()> {
    let refuse = |kind, message: String| {
        Err(GeomError::Output {
            path: path.to_path_buf(),
            kind,
            message,
        })
    };
    if path.file_name().is_none() {
        return refuse(ErrorKind::InvalidInput, "the path names no file".into());
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if dir.exists() && !dir.is_dir() {
        return refuse(
            ErrorKind::NotADirectory,
            format!("{} is a file, not a directory", dir.display()),
        );
    }
    if !dir.is_dir() {
        return refuse(
            ErrorKind::NotFound,
            format!("directory {} does not exist", dir.display()),
        );
    }
    if path.is_dir() {
        return refuse(ErrorKind::IsADirectory, "it is a directory".into());
    }
    let probe = dir.join(format!(".gagrasp-write-check-{}", std::process::id()));
    match fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => refuse(
            e.kind(),
            format!("directory {} is not writable ({e})", dir.display()),
        ),
    }
}

/// Writes `bytes` to `path` so that readers see either the old file or the complete new one:
/// the data goes to `path.<pid>.tmp` in the same directory, is flushed to disk, then renamed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_all(&[(path, bytes)])
}

/// Writes several files as one: every file's bytes go to its temporary sibling first, and only
/// when all of them are on disk are they renamed into place, so a failure (a full disk, an
/// unwritable name) leaves none of the new files behind.
pub fn write_atomic_all(files: &[(&Path, &[u8])]) -> Result<()> {
    if let Some((path, _)) = files.iter().find(|(p, _)| p.is_dir()) {
        return Err(GeomError::io(
            path,
            "cannot write",
            std::io::Error::other("a directory is in the way"),
        ));
    }
    let mut written: Vec<std::path::PathBuf> = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        match write_temporary(path, bytes) {
            Ok(tmp) => written.push(tmp),
            Err(e) => {
                written.iter().for_each(|t| drop(fs::remove_file(t)));
                return Err(e);
            }
        }
    }
    for (k, ((path, _), tmp)) in files.iter().zip(&written).enumerate() {
        if let Err(e) = fs::rename(tmp, path) {
            written[k..].iter().for_each(|t| drop(fs::remove_file(t)));
            return Err(GeomError::io(path, "cannot write", e));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn several_files_are_written_together_or_not_at_all() {
        let dir = std::env::temp_dir().join(format!("geom-atomic-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        let (a, b) = (dir.join("a.json"), dir.join("b.pt"));
        write_atomic_all(&[(&a, b"one"), (&b, b"two")]).unwrap();
        assert_eq!(fs::read(&a).unwrap(), b"one");
        assert_eq!(fs::read(&b).unwrap(), b"two");
        // a directory where the second file goes: neither file changes, no temporary is left
        let (c, d) = (dir.join("c.json"), dir.join("d.pt"));
        fs::create_dir_all(&d).unwrap();
        assert!(write_atomic_all(&[(&c, b"three"), (&d, b"four")]).is_err());
        assert!(!c.exists());
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.file_name()))
            .collect();
        assert_eq!(names.len(), 3, "{names:?}");
        let _ = fs::remove_dir_all(&dir);
    }
}
