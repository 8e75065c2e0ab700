//! Atomic file writes: write a sibling temporary file, then rename it over the target.

use std::fs;
use std::io::Write;
use std::path::Path;

use crate::error::{GeomError, Result};

/// Writes `bytes` to `path` so that readers see either the old file or the complete new one:
/// the data goes to `path.<pid>.tmp` in the same directory, is flushed to disk, then renamed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(|e| GeomError::io(dir, "cannot create directory", e))?;
    }
    let mut tmp_name = path.as_os_str().to_owned();
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = std::path::PathBuf::from(tmp_name);
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = fs::remove_file(&tmp);
        GeomError::io(path, "cannot write", e)
    })
}
