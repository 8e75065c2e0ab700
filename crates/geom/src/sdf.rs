//! A signed distance field sampled on a regular grid, with trilinear interpolation and its gradient.

use std::path::Path;

use rayon::prelude::*;

use crate::error::{GeomError, Result};
use crate::mesh::Mesh;
use crate::mesh_query::{MeshQuery, NearestHint};
use crate::vec3::{norm, sub, Vec3};

/// How the grid is laid out around the mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdfOptions {
    /// Number of cells along the longest axis of the padded bounding box (cells are cubes).
    pub resolution: usize,
    /// Margin added on every side of the mesh's bounding box, in metres.
    pub padding: f64,
}

impl Default for SdfOptions {
    /// 64 cells along the longest side, 2 cm margin.
    fn default() -> Self {
        SdfOptions {
            resolution: 64,
            padding: 0.02,
        }
    }
}

/// An interpolated signed distance and its gradient, in `f32` for batched use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdfSample {
    /// Negative inside, positive outside (metres).
    pub distance: f32,
    /// `∇d` of the interpolant (unit length away from the medial axis).
    pub gradient: [f32; 3],
}

/// Signed distance `d(x)` (negative inside) stored at the nodes `origin + h (i, j, k)` of a regular grid,
/// `0 <= i < dims[0]` etc., node values from the exact [`MeshQuery::signed_distance`] (unsigned distance
/// to the nearest triangle, sign from the generalised winding number, so open meshes work).
///
/// Between nodes `d` is trilinear: with `u = (x - origin) / h`, cell `c = ⌊u⌋` and `f = u - c`,
/// `d = Σ_{a,b,e ∈ {0,1}} d_{c+(a,b,e)} w_a(f_x) w_b(f_y) w_e(f_z)`, `w_0(t) = 1 - t`, `w_1(t) = t`;
/// the gradient is the exact derivative of that interpolant (piecewise, divided by `h`).
/// Outside the grid: `d(x) = d(clamp(x)) + |x - clamp(x)|`, gradient `(x - clamp(x)) / |x - clamp(x)|`.
#[derive(Debug, Clone, PartialEq)]
pub struct SignedDistanceField {
    origin: Vec3,
    spacing: f64,
    dims: [usize; 3],
    values: Vec<f32>,
}

impl SignedDistanceField {
    /// Samples the exact signed distance of `mesh` on the grid (in parallel over slabs).
    pub fn build(mesh: &Mesh, options: &SdfOptions) -> Result<Self> {
        Self::build_with_query(&MeshQuery::new(mesh), mesh, options)
    }

    /// Like [`SignedDistanceField::build`], reusing an existing BVH of the same mesh.
    pub fn build_with_query(query: &MeshQuery, mesh: &Mesh, options: &SdfOptions) -> Result<Self> {
        if options.resolution < 2 || options.resolution > 2048 {
            return Err(GeomError::InvalidArgument(format!(
                "SDF resolution {} must be in 2..=2048",
                options.resolution
            )));
        }
        if !(options.padding.is_finite() && options.padding >= 0.0) {
            return Err(GeomError::InvalidArgument(format!(
                "SDF padding {} must be finite and non-negative",
                options.padding
            )));
        }
        let b = mesh.bounds();
        let origin = [
            b.min[0] - options.padding,
            b.min[1] - options.padding,
            b.min[2] - options.padding,
        ];
        let ext = b.extent();
        let longest = ext.iter().fold(0.0f64, |a, &e| a.max(e)) + 2.0 * options.padding;
        let spacing = longest / options.resolution as f64;
        let dims = [0, 1, 2].map(|k| {
            (((ext[k] + 2.0 * options.padding) / spacing).ceil() as usize)
                .clamp(1, options.resolution)
                + 1
        });
        let slab = dims[0] * dims[1];
        let mut values = vec![0f32; slab * dims[2]];
        values
            .par_chunks_mut(dims[0])
            .enumerate()
            .for_each(|(row, out)| {
                let (j, k) = (row % dims[1], row / dims[1]);
                let mut hint = NearestHint::default();
                for (i, v) in out.iter_mut().enumerate() {
                    let p = [
                        origin[0] + spacing * i as f64,
                        origin[1] + spacing * j as f64,
                        origin[2] + spacing * k as f64,
                    ];
                    *v = query.signed_distance_hinted(p, &mut hint).distance as f32;
                }
            });
        Ok(SignedDistanceField {
            origin,
            spacing,
            dims,
            values,
        })
    }

    /// The grid's first node (metres).
    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// Node spacing `h` (metres).
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Node counts along x, y, z.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// Node values, x fastest then y then z.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    #[inline]
    fn at(&self, i: usize, j: usize, k: usize) -> f64 {
        self.values[i + self.dims[0] * (j + self.dims[1] * k)] as f64
    }

    /// Interpolated signed distance and gradient at `p` (see the type's documentation).
    pub fn distance_and_gradient(&self, p: Vec3) -> (f64, Vec3) {
        let mut q = p;
        let mut cell = [0usize; 3];
        let mut f = [0.0; 3];
        for a in 0..3 {
            let hi = self.origin[a] + self.spacing * (self.dims[a] - 1) as f64;
            q[a] = p[a].clamp(self.origin[a], hi);
            let u = (q[a] - self.origin[a]) / self.spacing;
            let c = (u.floor() as usize).min(self.dims[a].saturating_sub(2));
            cell[a] = c;
            f[a] = (u - c as f64).clamp(0.0, 1.0);
        }
        let [i, j, k] = cell;
        let [fx, fy, fz] = f;
        let c = |a: usize, b: usize, e: usize| self.at(i + a, j + b, k + e);
        let (c000, c100, c010, c110) = (c(0, 0, 0), c(1, 0, 0), c(0, 1, 0), c(1, 1, 0));
        let (c001, c101, c011, c111) = (c(0, 0, 1), c(1, 0, 1), c(0, 1, 1), c(1, 1, 1));
        let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
        let x00 = lerp(c000, c100, fx);
        let x10 = lerp(c010, c110, fx);
        let x01 = lerp(c001, c101, fx);
        let x11 = lerp(c011, c111, fx);
        let y0 = lerp(x00, x10, fy);
        let y1 = lerp(x01, x11, fy);
        let value = lerp(y0, y1, fz);
        let dx = lerp(
            lerp(c100 - c000, c110 - c010, fy),
            lerp(c101 - c001, c111 - c011, fy),
            fz,
        );
        let dy = lerp(x10 - x00, x11 - x01, fz);
        let dz = y1 - y0;
        let h = self.spacing;
        let outside = sub(p, q);
        let d_out = norm(outside);
        if d_out > 0.0 {
            let g = [outside[0] / d_out, outside[1] / d_out, outside[2] / d_out];
            (value + d_out, g)
        } else {
            (value, [dx / h, dy / h, dz / h])
        }
    }

    /// Interpolated signed distance at `p`.
    pub fn distance(&self, p: Vec3) -> f64 {
        self.distance_and_gradient(p).0
    }

    /// Batched query over `f32` points, in parallel.
    pub fn sample_batch(&self, points: &[[f32; 3]]) -> Vec<SdfSample> {
        points
            .par_iter()
            .with_min_len(1024)
            .map(|p| {
                let (d, g) = self.distance_and_gradient(crate::vec3::from_f32(*p));
                SdfSample {
                    distance: d as f32,
                    gradient: crate::vec3::to_f32(g),
                }
            })
            .collect()
    }

    /// Serialises the grid: magic `GGSDF001`, dims (3 × u64), origin (3 × f64), spacing (f64), values (f32),
    /// all little-endian.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(64 + 4 * self.values.len());
        out.extend_from_slice(MAGIC);
        for d in self.dims {
            out.extend_from_slice(&(d as u64).to_le_bytes());
        }
        for o in self.origin {
            out.extend_from_slice(&o.to_le_bytes());
        }
        out.extend_from_slice(&self.spacing.to_le_bytes());
        for v in &self.values {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// Parses [`SignedDistanceField::to_bytes`]; `source` names the input in errors.
    pub fn from_bytes(bytes: &[u8], source: &Path) -> Result<Self> {
        let bad = |m: String| GeomError::malformed(source, "SDF grid", m);
        if bytes.len() < HEADER || &bytes[..8] != MAGIC {
            return Err(bad(format!(
                "missing magic {:?} or header shorter than {HEADER} bytes",
                String::from_utf8_lossy(MAGIC)
            )));
        }
        let u64_at = |o: usize| u64::from_le_bytes(bytes[o..o + 8].try_into().unwrap_or([0; 8]));
        let f64_at = |o: usize| f64::from_bits(u64_at(o));
        let dims = [u64_at(8), u64_at(16), u64_at(24)];
        if dims.iter().any(|&d| !(2..=4096).contains(&d)) {
            return Err(bad(format!("implausible dimensions {dims:?}")));
        }
        let dims = dims.map(|d| d as usize);
        let n = dims[0] * dims[1] * dims[2];
        if bytes.len() != HEADER + 4 * n {
            return Err(bad(format!(
                "expected {} bytes for dimensions {dims:?}, found {} (truncated?)",
                HEADER + 4 * n,
                bytes.len()
            )));
        }
        let origin = [f64_at(32), f64_at(40), f64_at(48)];
        let spacing = f64_at(56);
        if !(spacing.is_finite() && spacing > 0.0) || origin.iter().any(|o| !o.is_finite()) {
            return Err(bad(format!(
                "invalid origin {origin:?} or spacing {spacing}"
            )));
        }
        let values: Vec<f32> = bytes[HEADER..]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!("node {i} is not finite")));
        }
        Ok(SignedDistanceField {
            origin,
            spacing,
            dims,
            values,
        })
    }

    /// Writes the grid atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        crate::atomic::write_atomic(path, &self.to_bytes())
    }

    /// Reads a grid written by [`SignedDistanceField::save`].
    pub fn load(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| GeomError::io(path, "cannot read", e))?;
        Self::from_bytes(&bytes, path)
    }
}

const MAGIC: &[u8; 8] = b"GGSDF001";
const HEADER: usize = 64;
