//! The object's signed distance as a twice-differentiable field for the synthesis energy: the
//! trilinear interpolant of the grid nodes (the grasp energy of DexGraspNet samples its SDF this
//! way), where `diffphys::ObjectField` is the C² cubic B-spline the physics loss needs.
//!
//! [`TrilinearField`] re-interpolates the nodes of a [`geom::SignedDistanceField`] trilinearly in `f64`:
//! with `u = (x - o) / h`, cell `c = ⌊u⌋`, `f = u - c`,
//! `d(x) = Σ_{a,b,e ∈ {0,1}} d_{c+(a,b,e)} w_a(f_x) w_b(f_y) w_e(f_z)`, `w_0 = 1 - t`, `w_1 = t`,
//! so the gradient `∇d` and the Hessian `∇²d` (zero diagonal, mixed terms from `w'_0 = -1`, `w'_1 = 1`)
//! are exact derivatives of the interpolant inside a cell. Outside the grid,
//! `d(x) = d(q) + |x - q|` with `q = clamp(x)`, differentiated exactly as well. The contact normal is
//! `n = ∇d / |∇d|` with `∂n/∂x = (I - n nᵀ) ∇²d / |∇d|`.
//!
//! The interpolant is a convex combination of a cell's eight nodes, so it is negative only in cells
//! with a negative node: [`TrilinearField::may_be_inside`] is false outside the box of those cells,
//! where `d ≥ 0` exactly, and the energy skips such points without sampling them.

use geom::vec3::{from_f32, Vec3};
use geom::{sample_surface, Mesh, SignedDistanceField};

/// The object's SDF grid for the energy, by default (the synthesis job's and the polish's): cells
/// along the longest side of the padded box, and the padding (m).
pub const DEFAULT_SDF_RESOLUTION: usize = 64;
pub const DEFAULT_SDF_PADDING: f64 = 0.05;

/// Object surface samples for the energy's hand-primitive penetration term, by default.
pub const DEFAULT_OBJECT_POINTS: usize = 512;

/// `count` samples of `mesh`'s surface drawn with `seed`, in `f64`: the object points the energy
/// pushes out of the hand's collision primitives.
pub fn surface_samples(mesh: &Mesh, count: usize, seed: u64) -> Vec<Vec3> {
    sample_surface(mesh, count, seed)
        .points_f32()
        .into_iter()
        .map(from_f32)
        .collect()
}

/// A 3×3 matrix, row-major.
pub type Mat3 = [[f64; 3]; 3];

/// Distance, gradient and Hessian at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSample {
    pub distance: f64,
    pub gradient: Vec3,
    pub hessian: Mat3,
}

impl FieldSample {
    /// The unit outward normal `∇d/|∇d|` and its Jacobian `∂n/∂x`.
    pub fn normal_with_jacobian(&self) -> (Vec3, Mat3) {
        let g = self.gradient;
        let len = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt().max(1e-12);
        let n = [g[0] / len, g[1] / len, g[2] / len];
        let mut j = [[0.0; 3]; 3];
        for (a, row) in j.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate() {
                *v = (0..3)
                    .map(|k| {
                        let p = if a == k { 1.0 } else { 0.0 } - n[a] * n[k];
                        p * self.hessian[k][b]
                    })
                    .sum::<f64>()
                    / len;
            }
        }
        (n, j)
    }
}

/// A trilinear signed distance field with exact first and second derivatives.
#[derive(Debug, Clone, PartialEq)]
pub struct TrilinearField {
    origin: Vec3,
    spacing: f64,
    dims: [usize; 3],
    values: Vec<f64>,
    /// The box of the cells with a negative node (empty when there are none).
    inside_lo: Vec3,
    inside_hi: Vec3,
}

impl TrilinearField {
    /// The field of a sampled grid (same nodes, `f64` interpolation).
    pub fn from_grid(grid: &SignedDistanceField) -> Self {
        let (origin, spacing, dims) = (grid.origin(), grid.spacing(), grid.dims());
        let values: Vec<f64> = grid.values().iter().map(|&v| v as f64).collect();
        let mut lo = [usize::MAX; 3];
        let mut hi = [0usize; 3];
        for (n, _) in values.iter().enumerate().filter(|(_, v)| **v < 0.0) {
            let idx = [
                n % dims[0],
                (n / dims[0]) % dims[1],
                n / (dims[0] * dims[1]),
            ];
            for a in 0..3 {
                lo[a] = lo[a].min(idx[a]);
                hi[a] = hi[a].max(idx[a]);
            }
        }
        let (inside_lo, inside_hi) = if lo[0] == usize::MAX {
            ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3])
        } else {
            (
                [0, 1, 2].map(|a| origin[a] + spacing * (lo[a] as f64 - 1.0)),
                [0, 1, 2].map(|a| origin[a] + spacing * (hi[a] as f64 + 1.0)),
            )
        };
        TrilinearField {
            origin,
            spacing,
            dims,
            values,
            inside_lo,
            inside_hi,
        }
    }

    /// False where the field is certainly non-negative (outside every cell with a negative node).
    pub fn may_be_inside(&self, p: Vec3) -> bool {
        (0..3).all(|a| p[a] >= self.inside_lo[a] && p[a] <= self.inside_hi[a])
    }

    fn at(&self, i: usize, j: usize, k: usize) -> f64 {
        self.values[i + self.dims[0] * (j + self.dims[1] * k)]
    }

    /// Signed distance only.
    pub fn distance(&self, p: Vec3) -> f64 {
        self.sample(p).distance
    }

    /// Distance, gradient and Hessian at `p`.
    pub fn sample(&self, p: Vec3) -> FieldSample {
        let h = self.spacing;
        let mut q = p;
        let mut cell = [0usize; 3];
        let mut f = [0.0; 3];
        let mut clamped = [false; 3];
        for a in 0..3 {
            let hi = self.origin[a] + h * (self.dims[a] - 1) as f64;
            q[a] = p[a].clamp(self.origin[a], hi);
            clamped[a] = q[a] != p[a];
            let u = (q[a] - self.origin[a]) / h;
            let c = (u.floor().max(0.0) as usize).min(self.dims[a].saturating_sub(2));
            cell[a] = c;
            f[a] = (u - c as f64).clamp(0.0, 1.0);
        }
        let w = |t: f64, s: usize| if s == 0 { 1.0 - t } else { t };
        let dw = |s: usize| if s == 0 { -1.0 } else { 1.0 };
        let mut d = 0.0;
        let mut g = [0.0; 3];
        let mut hs = [[0.0; 3]; 3];
        for e in 0..2 {
            for b in 0..2 {
                for a in 0..2 {
                    let c = self.at(cell[0] + a, cell[1] + b, cell[2] + e);
                    let (wx, wy, wz) = (w(f[0], a), w(f[1], b), w(f[2], e));
                    let (dx, dy, dz) = (dw(a), dw(b), dw(e));
                    d += c * wx * wy * wz;
                    g[0] += c * dx * wy * wz;
                    g[1] += c * wx * dy * wz;
                    g[2] += c * wx * wy * dz;
                    hs[0][1] += c * dx * dy * wz;
                    hs[0][2] += c * dx * wy * dz;
                    hs[1][2] += c * wx * dy * dz;
                }
            }
        }
        hs[1][0] = hs[0][1];
        hs[2][0] = hs[0][2];
        hs[2][1] = hs[1][2];
        for a in 0..3 {
            g[a] = if clamped[a] { 0.0 } else { g[a] / h };
            for b in 0..3 {
                hs[a][b] = if clamped[a] || clamped[b] {
                    0.0
                } else {
                    hs[a][b] / (h * h)
                };
            }
        }
        let out = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
        let r = (out[0] * out[0] + out[1] * out[1] + out[2] * out[2]).sqrt();
        if r > 0.0 {
            let u = [out[0] / r, out[1] / r, out[2] / r];
            d += r;
            for a in 0..3 {
                g[a] += u[a];
                for b in 0..3 {
                    let proj = if a == b && clamped[a] { 1.0 } else { 0.0 };
                    hs[a][b] += (proj - u[a] * u[b]) / r;
                }
            }
        }
        FieldSample {
            distance: d,
            gradient: g,
            hessian: hs,
        }
    }
}
