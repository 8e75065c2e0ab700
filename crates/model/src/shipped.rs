//! The shipped checkpoint (the model trained on the synthesised dataset), found wherever the
//! program that links this crate runs: the source tree's `checkpoints/gagrasp` while it exists,
//! otherwise the copy compiled into the program, unpacked once into the user's cache. An installed
//! binary (`cargo install --path crates/cli`) or Python package (`pip install crates/py`)
//! therefore works after its source tree is gone.

use crate::error::{ModelError, Result};
use std::path::{Path, PathBuf};

/// The source tree's copy, as the build saw it.
const SOURCE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../checkpoints/gagrasp");
/// The embedded copy: `config.json` and the EMA weights (what sampling loads).
const CONFIG: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../checkpoints/gagrasp/config.json"
));
const WEIGHTS: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../checkpoints/gagrasp/model.safetensors"
));

/// The folder the embedded checkpoint is unpacked into: `$GAGRASP_CACHE`, else
/// `$XDG_CACHE_HOME/gagrasp`, else `~/.cache/gagrasp`; one subfolder per build of the weights.
fn cache_dir() -> Option<PathBuf> {
    let root = std::env::var_os("GAGRASP_CACHE")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("XDG_CACHE_HOME").map(|d| PathBuf::from(d).join("gagrasp")))
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/gagrasp")))?;
    let tag = format!("{:016x}", crate::data::bytes_hash(WEIGHTS));
    Some(root.join("checkpoints").join(format!("gagrasp-{tag}")))
}

/// Writes the embedded checkpoint into `dir` (both files atomically; an existing complete copy
/// is left as it is).
fn unpack_into(dir: &Path) -> Result<()> {
    let (config, weights) = (dir.join("config.json"), dir.join("model.safetensors"));
    let complete =
        |p: &Path, bytes: &[u8]| std::fs::metadata(p).is_ok_and(|m| m.len() == bytes.len() as u64);
    if complete(&config, CONFIG) && complete(&weights, WEIGHTS) {
        return Ok(());
    }
    geom::write_atomic_all(&[(&weights, WEIGHTS), (&config, CONFIG)]).map_err(|e| {
        ModelError::checkpoint(
            dir,
            format!("cannot unpack the shipped checkpoint here: {e}"),
        )
    })
}

/// The shipped checkpoint's directory (see the module doc); an error says where it looked.
pub fn checkpoint() -> Result<PathBuf> {
    let source = PathBuf::from(SOURCE);
    if source.join("config.json").is_file() && source.join("model.safetensors").is_file() {
        return Ok(source);
    }
    let dir = cache_dir().ok_or_else(|| {
        ModelError::checkpoint(
            SOURCE,
            "the shipped checkpoint is not here, and there is no cache folder to unpack it into (set GAGRASP_CACHE or HOME)",
        )
    })?;
    unpack_into(&dir)?;
    Ok(dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_checkpoint_unpacks_and_opens() {
        let dir = std::env::temp_dir().join(format!("gagrasp-shipped-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        unpack_into(&dir).expect("unpacks");
        let ckpt = crate::Checkpoint::open(&dir).expect("opens");
        let source = crate::Checkpoint::open(Path::new(SOURCE)).expect("source checkpoint");
        assert_eq!(ckpt.meta, source.meta);
        assert_eq!(
            std::fs::read(dir.join("model.safetensors")).unwrap(),
            WEIGHTS
        );
        // a second call leaves the complete copy as it is
        unpack_into(&dir).expect("again");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
