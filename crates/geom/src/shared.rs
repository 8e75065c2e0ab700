//! Locating the read-only reference folder `../shared/data` that tests and benchmarks may use.

use std::path::{Path, PathBuf};

/// Finds `shared/data`: first `$GAGRASP_SHARED/data` (the variable points at the `shared/` folder),
/// then a sibling `shared/data` of the current directory or any of its ancestors, then the same walk
/// from this crate's source directory. `None` when nothing is found (callers skip what needs it).
pub fn shared_data_dir() -> Option<PathBuf> {
    if let Some(root) = std::env::var_os("GAGRASP_SHARED") {
        let data = PathBuf::from(root).join("data");
        if data.is_dir() {
            return Some(data);
        }
    }
    let walk = |start: &Path| {
        start
            .ancestors()
            .map(|a| a.join("shared").join("data"))
            .find(|d| d.is_dir())
    };
    std::env::current_dir()
        .ok()
        .and_then(|d| walk(&d))
        .or_else(|| walk(Path::new(env!("CARGO_MANIFEST_DIR"))))
}
