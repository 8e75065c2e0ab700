//! Area-weighted uniform sampling of a mesh surface, with the face normal at each sample.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::mesh::{triangle_area, Mesh};
use crate::vec3::{add, scale, to_f32, Vec3};

/// The number of object points the model sees, as in the paper (2048).
pub const DEFAULT_OBJECT_POINTS: usize = 2048;

/// Points on a surface with their unit outward normals and the triangle each came from.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceSamples {
    pub points: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub triangles: Vec<u32>,
}

impl SurfaceSamples {
    /// The points narrowed to `f32`.
    pub fn points_f32(&self) -> Vec<[f32; 3]> {
        self.points.iter().map(|&p| to_f32(p)).collect()
    }

    /// The normals narrowed to `f32`.
    pub fn normals_f32(&self) -> Vec<[f32; 3]> {
        self.normals.iter().map(|&p| to_f32(p)).collect()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// Draws `n` points uniformly over the surface area, deterministic for a given `seed` (ChaCha8).
///
/// A triangle is picked with probability `A_t / Σ A`, then a point inside it with
/// `p = (1 - √u) a + √u (1 - v) b + √u v c`, `u, v ~ U[0, 1)`, which is uniform on the triangle.
pub fn sample_surface(mesh: &Mesh, n: usize, seed: u64) -> SurfaceSamples {
    let mut cumulative = Vec::with_capacity(mesh.triangles().len());
    let mut total = 0.0;
    for t in 0..mesh.triangles().len() {
        let [a, b, c] = mesh.triangle(t);
        total += triangle_area(a, b, c);
        cumulative.push(total);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = SurfaceSamples {
        points: Vec::with_capacity(n),
        normals: Vec::with_capacity(n),
        triangles: Vec::with_capacity(n),
    };
    for _ in 0..n {
        let x = rng.random::<f64>() * total;
        let t = cumulative
            .partition_point(|&c| c <= x)
            .min(cumulative.len() - 1);
        let [a, b, c] = mesh.triangle(t);
        let su = rng.random::<f64>().sqrt();
        let v = rng.random::<f64>();
        let p = add(
            add(scale(a, 1.0 - su), scale(b, su * (1.0 - v))),
            scale(c, su * v),
        );
        out.points.push(p);
        out.normals.push(mesh.face_normal(t));
        out.triangles.push(t as u32);
    }
    out
}
