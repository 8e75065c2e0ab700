//! One writer per output directory: a run holds a lock file in it (its process id) while it writes,
//! so a second run into the same directory is refused instead of interleaving its files with the
//! first's (training's `metrics.csv` and checkpoints, synthesis's chunks). A lock left by a process
//! that no longer exists (a killed run) is taken over.

use crate::error::{GeomError, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A held lock; dropping it removes the file, and the output directory too when the lock created
/// it and the run left it empty (a run that failed before writing anything).
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
    created: Option<PathBuf>,
}

/// Whether process `pid` is running (Linux `/proc`; elsewhere every holder counts as running).
fn alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

impl OutputLock {
    /// Takes the lock `out/file` (`out` created if missing) for a run of `kind` ("training run"), or
    /// fails naming the run that holds it.
    pub fn acquire(out: &Path, file: &str, kind: &str) -> Result<Self> {
        let created = (!out.exists()).then(|| out.to_path_buf());
        std::fs::create_dir_all(out).map_err(|e| GeomError::io(out, "cannot create", e))?;
        let path = out.join(file);
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    write!(f, "{}", std::process::id())
                        .map_err(|e| GeomError::io(&path, "cannot write", e))?;
                    return Ok(OutputLock { path, created });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(&path)
                        .ok()
                        .and_then(|s| s.trim().parse::<u32>().ok());
                    match holder {
                        Some(pid) if alive(pid) => {
                            return Err(GeomError::InUse {
                                path: out.to_path_buf(),
                                kind: kind.to_string(),
                                pid,
                                lock: path,
                            })
                        }
                        _ => {
                            std::fs::remove_file(&path)
                                .map_err(|e| GeomError::io(&path, "cannot remove a stale", e))?;
                        }
                    }
                }
                Err(e) => return Err(GeomError::io(&path, "cannot create", e)),
            }
        }
        Err(GeomError::io(
            &path,
            "cannot take the lock",
            std::io::Error::other("another run keeps recreating it"),
        ))
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
        if let Some(dir) = &self.created {
            // removes only an empty directory
            let _ = std::fs::remove_dir(dir);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LOCK: &str = ".test.lock";

    #[test]
    fn a_second_run_is_refused_and_a_stale_lock_taken_over() {
        let dir = std::env::temp_dir().join(format!("geom-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let first = OutputLock::acquire(&dir, LOCK, "test run").expect("first");
        let err = OutputLock::acquire(&dir, LOCK, "test run")
            .unwrap_err()
            .to_string();
        assert!(err.contains("in use by another test run"), "{err}");
        drop(first);
        assert!(
            !dir.exists(),
            "the lock created the directory, and the run left it empty"
        );
        std::fs::create_dir_all(&dir).unwrap();
        // a lock whose process is gone (pid 0 is never a process's in /proc)
        std::fs::write(dir.join(LOCK), "0").unwrap();
        let taken = OutputLock::acquire(&dir, LOCK, "test run").expect("stale lock taken over");
        drop(taken);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
