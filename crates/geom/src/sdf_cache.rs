//! On-disk cache of built SDF grids, keyed by the mesh's content hash and the grid options.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::error::Result;
use crate::mesh::Mesh;
use crate::sdf::{SdfOptions, SignedDistanceField};

/// A directory of `<key>.sdf` files; `key = sha256(mesh hash, resolution, padding, format version)`.
#[derive(Debug, Clone)]
pub struct SdfCache {
    dir: PathBuf,
}

impl SdfCache {
    /// A cache in `dir` (created on first write).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        SdfCache { dir: dir.into() }
    }

    /// The cache directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The file that holds (or will hold) the grid of `mesh` under `options`.
    pub fn path_for(&self, mesh: &Mesh, options: &SdfOptions) -> PathBuf {
        let mut h = Sha256::new();
        h.update(b"gagrasp-sdf-v1");
        h.update(mesh.content_hash().as_bytes());
        h.update((options.resolution as u64).to_le_bytes());
        h.update(options.padding.to_le_bytes());
        let key: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
        self.dir.join(format!("{key}.sdf"))
    }

    /// The cached grid when a valid one exists, otherwise builds it and stores it (atomically).
    /// An unreadable or corrupt cache file is rebuilt and replaced. Returns the grid and whether it came from disk.
    pub fn load_or_build(
        &self,
        mesh: &Mesh,
        options: &SdfOptions,
    ) -> Result<(SignedDistanceField, bool)> {
        let path = self.path_for(mesh, options);
        if let Ok(grid) = SignedDistanceField::load(&path) {
            return Ok((grid, true));
        }
        let grid = SignedDistanceField::build(mesh, options)?;
        grid.save(&path)?;
        Ok((grid, false))
    }
}
