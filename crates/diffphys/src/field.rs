//! The object's signed distance field as the contact model sees it: a cubic B-spline over the nodes of
//! a [`geom::SignedDistanceField`] grid, with its exact gradient and Hessian.
//!
//! # Why a B-spline (the grid analogue of Fast-Grasp'D's Phong normals)
//! The trilinear interpolant's gradient is piecewise constant along each axis inside a cell and jumps
//! across cell faces, so contact normals computed from it are faceted, just like the face normals of a
//! flat-shaded mesh. Fast-Grasp'D (Turpin et al. 2023) blends the closest point with a Phong-style
//! point built
//! from interpolated vertex normals to get normals that vary continuously over a face. On a grid the same
//! role is played by a smoother interpolant: with the uniform cubic B-spline
//! `d(x) = Σ_{a,b,e=0..3} B_a(f_x) B_b(f_y) B_e(f_z) D[c_x - 1 + a, c_y - 1 + b, c_z - 1 + e]`
//! (`u = (x - origin)/h`, `c = ⌊u⌋`, `f = u - c`, `B_0 = (1-t)³/6`, `B_1 = (3t³ - 6t² + 4)/6`,
//! `B_2 = (-3t³ + 3t² + 3t + 1)/6`, `B_3 = t³/6`) the distance is C², so the normal
//! `n = ∇d / |∇d|` is C¹ and has the Jacobian `∂n/∂x = (I - n nᵀ) H / |∇d|` everywhere. That makes
//! the contact normal differentiable in the hand point position, and the whole loss smooth enough for
//! central finite differences. The B-spline approximates rather than interpolates: it moves the surface by
//! about `h² Δd / 6` (0.1 mm for a 4 cm sphere on a 3 mm grid).

use geom::vec3::{norm, sub, Vec3};
use geom::{Mesh, SdfCache, SdfOptions, SignedDistanceField};

use crate::error::{DiffPhysError, Result};

/// Distance, gradient and Hessian of the B-spline field at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSample {
    /// Signed distance (metres, negative inside).
    pub distance: f64,
    /// `∇d`.
    pub gradient: Vec3,
    /// `∇²d` (symmetric).
    pub hessian: [Vec3; 3],
}

/// How [`ObjectField::from_mesh`] lays out its grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldOptions {
    /// Cells along the longest side of the padded bounding box.
    pub resolution: usize,
    /// Margin around the mesh's bounding box (metres). The B-spline is defined up to about
    /// `padding - 2 h` outside the box; hand points beyond that are never contact candidates.
    pub padding: f64,
}

impl Default for FieldOptions {
    /// 64 cells, 3 cm margin (room for the largest default contact padding plus the candidate margin).
    fn default() -> Self {
        FieldOptions {
            resolution: 64,
            padding: 0.03,
        }
    }
}

/// The object as the simulation sees it: the SDF grid, the centre of mass `c` (volume centroid of the
/// mesh) and the bounding radius `ρ = max_v |v - c|` that sets the unit-mass sphere inertia
/// `I = 0.4 ρ²` and the angular weight of the stability loss.
#[derive(Debug, Clone)]
pub struct ObjectField {
    grid: SignedDistanceField,
    centre: Vec3,
    radius: f64,
}

impl ObjectField {
    /// Builds the SDF grid of `mesh` and its mass properties.
    pub fn from_mesh(mesh: &Mesh, options: &FieldOptions) -> Result<Self> {
        check_solid(mesh)?;
        let grid = SignedDistanceField::build(mesh, &sdf_options(options))?;
        let (centre, radius) = mass_properties(mesh);
        Self::from_grid(grid, centre, radius)
    }

    /// Like [`ObjectField::from_mesh`], reading the grid from `cache` when it holds it (and storing it
    /// there otherwise).
    pub fn from_mesh_cached(mesh: &Mesh, options: &FieldOptions, cache: &SdfCache) -> Result<Self> {
        check_solid(mesh)?;
        let (grid, _) = cache.load_or_build(mesh, &sdf_options(options))?;
        let (centre, radius) = mass_properties(mesh);
        Self::from_grid(grid, centre, radius)
    }

    /// Wraps an existing grid (e.g. from [`geom::SdfCache`]) with the given centre of mass and radius.
    pub fn from_grid(grid: SignedDistanceField, centre: Vec3, radius: f64) -> Result<Self> {
        if grid.dims().iter().any(|&d| d < 4) {
            return Err(DiffPhysError::config(
                "object field",
                format!(
                    "grid {:?} has fewer than 4 nodes along an axis (the cubic B-spline needs 4)",
                    grid.dims()
                ),
            ));
        }
        if !(radius.is_finite() && radius > 0.0) || centre.iter().any(|c| !c.is_finite()) {
            return Err(DiffPhysError::config(
                "object field",
                format!("centre {centre:?} and radius {radius} must be finite, radius > 0"),
            ));
        }
        Ok(ObjectField {
            grid,
            centre,
            radius,
        })
    }

    /// The underlying grid.
    pub fn grid(&self) -> &SignedDistanceField {
        &self.grid
    }

    /// Centre of mass `c` (object frame).
    pub fn centre(&self) -> Vec3 {
        self.centre
    }

    /// Bounding radius `ρ` about `c`.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The cheap trilinear distance of the grid (used to pre-select contact candidates).
    pub fn coarse_distance(&self, p: Vec3) -> f64 {
        self.grid.distance(p)
    }

    /// The B-spline distance, gradient and Hessian at `p`, or `None` where its 4×4×4 node stencil
    /// leaves the grid (within two cells of the grid's border).
    pub fn sample(&self, p: Vec3) -> Option<FieldSample> {
        let o = self.grid.origin();
        let h = self.grid.spacing();
        let dims = self.grid.dims();
        let mut base = [0usize; 3];
        let mut w = [[[0.0; 4]; 3]; 3];
        for a in 0..3 {
            let u = (p[a] - o[a]) / h;
            let c = u.floor();
            if !(c >= 1.0 && c + 2.0 <= (dims[a] - 1) as f64) {
                return None;
            }
            base[a] = c as usize - 1;
            w[a] = bspline_weights(u - c, h);
        }
        let values = self.grid.values();
        let (nx, nxy) = (dims[0], dims[0] * dims[1]);
        let mut s = [0.0f64; 10];
        for (e, wz) in (0..4).map(|e| (e, [w[2][0][e], w[2][1][e], w[2][2][e]])) {
            let mut sy = [0.0f64; 6];
            for (b, wy) in (0..4).map(|b| (b, [w[1][0][b], w[1][1][b], w[1][2][b]])) {
                let row = base[0] + nx * (base[1] + b) + nxy * (base[2] + e);
                let mut sx = [0.0f64; 3];
                for a in 0..4 {
                    let v = values[row + a] as f64;
                    sx[0] += w[0][0][a] * v;
                    sx[1] += w[0][1][a] * v;
                    sx[2] += w[0][2][a] * v;
                }
                // sy: [v, dx, dxx, dy, dxy, dyy]
                sy[0] += wy[0] * sx[0];
                sy[1] += wy[0] * sx[1];
                sy[2] += wy[0] * sx[2];
                sy[3] += wy[1] * sx[0];
                sy[4] += wy[1] * sx[1];
                sy[5] += wy[2] * sx[0];
            }
            // s: [v, dx, dy, dz, dxx, dyy, dzz, dxy, dxz, dyz]
            s[0] += wz[0] * sy[0];
            s[1] += wz[0] * sy[1];
            s[2] += wz[0] * sy[3];
            s[3] += wz[1] * sy[0];
            s[4] += wz[0] * sy[2];
            s[5] += wz[0] * sy[5];
            s[6] += wz[2] * sy[0];
            s[7] += wz[0] * sy[4];
            s[8] += wz[1] * sy[1];
            s[9] += wz[1] * sy[3];
        }
        Some(FieldSample {
            distance: s[0],
            gradient: [s[1], s[2], s[3]],
            hessian: [[s[4], s[7], s[8]], [s[7], s[5], s[9]], [s[8], s[9], s[6]]],
        })
    }
}

/// Cubic B-spline weights at `t ∈ [0, 1)`: values, first and second derivatives with respect to
/// position (divided by `h` and `h²`).
fn bspline_weights(t: f64, h: f64) -> [[f64; 4]; 3] {
    let (t2, t3) = (t * t, t * t * t);
    let s = 1.0 - t;
    [
        [
            s * s * s / 6.0,
            (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0,
            (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0,
            t3 / 6.0,
        ],
        [
            -0.5 * s * s / h,
            (1.5 * t2 - 2.0 * t) / h,
            (-1.5 * t2 + t + 0.5) / h,
            0.5 * t2 / h,
        ],
        [
            s / (h * h),
            (3.0 * t - 2.0) / (h * h),
            (1.0 - 3.0 * t) / (h * h),
            t / (h * h),
        ],
    ]
}

fn sdf_options(o: &FieldOptions) -> SdfOptions {
    SdfOptions {
        resolution: o.resolution,
        padding: o.padding,
    }
}

/// The volume centroid `c` and the bounding radius `max_v |v − c|`.
/// Refuses a mesh that bounds no volume (a flat patch, a single triangle): its signed distance
/// has no inside, so contact and penetration mean nothing.
fn check_solid(mesh: &Mesh) -> Result<()> {
    if geom::MassProperties::of(mesh).is_some() {
        return Ok(());
    }
    Err(DiffPhysError::config(
        "object field",
        format!(
            "mesh {:?} bounds no volume (flat or open): the physics loss needs a closed surface",
            mesh.name()
        ),
    ))
}

fn mass_properties(mesh: &Mesh) -> (Vec3, f64) {
    let centre = volume_centroid(mesh);
    let radius = mesh
        .vertices()
        .iter()
        .map(|&v| norm(sub(v, centre)))
        .fold(0.0, f64::max);
    (centre, radius)
}

/// Volume centroid `Σ_t V_t (a + b + c) / 4 / Σ_t V_t` of the tetrahedra (origin, triangle); the
/// bounding-box centre when the signed volume is not positive (open or inverted meshes).
fn volume_centroid(mesh: &Mesh) -> Vec3 {
    let mut vol = 0.0;
    let mut acc = [0.0; 3];
    for t in 0..mesh.triangles().len() {
        let [a, b, c] = mesh.triangle(t);
        let v = geom::vec3::dot(a, geom::vec3::cross(b, c)) / 6.0;
        vol += v;
        for k in 0..3 {
            acc[k] += v * (a[k] + b[k] + c[k]) / 4.0;
        }
    }
    if vol > 0.0 {
        acc.map(|x| x / vol)
    } else {
        mesh.bounds().center()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mesh_that_bounds_no_volume_is_refused() {
        let patch = Mesh::new(
            "patch",
            vec![[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.05, 0.0]],
            vec![[0, 1, 2]],
        )
        .expect("one triangle");
        let err = ObjectField::from_mesh(&patch, &FieldOptions::default()).unwrap_err();
        assert!(err.to_string().contains("bounds no volume"), "{err}");
        let sphere = geom::primitives::sphere_mesh(0.04, 20).expect("sphere");
        assert!(ObjectField::from_mesh(&sphere, &FieldOptions::default()).is_ok());
    }
}
