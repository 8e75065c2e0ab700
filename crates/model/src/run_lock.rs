//! One training run per output directory: a run holds `OUT/.train.lock` (its process id) while it
//! trains, so a second run into the same directory is refused instead of interleaving its
//! `metrics.csv` and checkpoints with the first. A lock left by a process that no longer exists
//! (a killed run) is taken over.

use crate::error::{ModelError, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The lock file's name inside the output directory.
pub const LOCK_FILE: &str = ".train.lock";

/// A held lock; dropping it removes the file, and the output directory too when the lock created
/// it and the run left it empty (a run that failed before writing anything).
#[derive(Debug)]
pub struct RunLock {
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

impl RunLock {
    /// Takes the lock of `out` (created if missing), or fails naming the run that holds it.
    pub fn acquire(out: &Path) -> Result<Self> {
        let created = (!out.exists()).then(|| out.to_path_buf());
        std::fs::create_dir_all(out).map_err(|e| ModelError::io(out, "cannot create", e))?;
        let path = out.join(LOCK_FILE);
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    write!(f, "{}", std::process::id())
                        .map_err(|e| ModelError::io(&path, "cannot write", e))?;
                    return Ok(RunLock { path, created });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(&path)
                        .ok()
                        .and_then(|s| s.trim().parse::<u32>().ok());
                    match holder {
                        Some(pid) if alive(pid) => {
                            return Err(ModelError::config(
                                "--out",
                                format!(
                                    "{} is in use by another training run (process {pid}, {}); wait for it or train into another directory",
                                    out.display(),
                                    path.display()
                                ),
                            ))
                        }
                        _ => {
                            std::fs::remove_file(&path)
                                .map_err(|e| ModelError::io(&path, "cannot remove a stale", e))?;
                        }
                    }
                }
                Err(e) => return Err(ModelError::io(&path, "cannot create", e)),
            }
        }
        Err(ModelError::config(
            "--out",
            format!("cannot take the lock {}", path.display()),
        ))
    }
}

impl Drop for RunLock {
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

    #[test]
    fn a_second_run_is_refused_and_a_stale_lock_taken_over() {
        let dir = std::env::temp_dir().join(format!("model-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let first = RunLock::acquire(&dir).expect("first");
        let err = RunLock::acquire(&dir).unwrap_err().to_string();
        assert!(err.contains("in use by another training run"), "{err}");
        drop(first);
        assert!(
            !dir.exists(),
            "the lock created the directory, and the run left it empty"
        );
        std::fs::create_dir_all(&dir).unwrap();
        // a lock whose process is gone (pid 0 is never a process's in /proc)
        std::fs::write(dir.join(LOCK_FILE), "0").unwrap();
        let taken = RunLock::acquire(&dir).expect("stale lock taken over");
        drop(taken);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
