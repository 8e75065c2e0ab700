//! Triangulated primitive shapes (boxes, cylinders, capsules, spheres, ellipsoids), centred at the origin
//! with their axis along z, as used by URDF geometry and by tests.

use std::f64::consts::PI;

use crate::error::Result;
use crate::mesh::{Mesh, MeshValidation};
use crate::vec3::{cross, dot, sub, Vec3};

/// An axis-aligned box with the given half extents (12 triangles).
pub fn box_mesh(half: Vec3) -> Result<Mesh> {
    let v: Vec<Vec3> = (0..8)
        .map(|i| {
            [
                if i & 1 == 0 { -half[0] } else { half[0] },
                if i & 2 == 0 { -half[1] } else { half[1] },
                if i & 4 == 0 { -half[2] } else { half[2] },
            ]
        })
        .collect();
    let quads = [
        [0, 2, 6, 4],
        [1, 5, 7, 3],
        [0, 4, 5, 1],
        [2, 3, 7, 6],
        [0, 1, 3, 2],
        [4, 6, 7, 5],
    ];
    let tris = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    convex("box", v, tris)
}

/// A sphere of `radius` as a latitude-longitude mesh with `segments` around and `segments / 2` rings.
pub fn sphere_mesh(radius: f64, segments: usize) -> Result<Mesh> {
    let rings = (segments / 2).max(2);
    let profile: Vec<(f64, f64)> = (0..=rings)
        .map(|i| {
            let a = PI * i as f64 / rings as f64 - PI / 2.0;
            (radius * a.cos(), radius * a.sin())
        })
        .collect();
    lathe("sphere", &profile, segments)
}

/// An ellipsoid with semi-axes `radii` (a scaled sphere mesh).
pub fn ellipsoid_mesh(radii: Vec3, segments: usize) -> Result<Mesh> {
    sphere_mesh(1.0, segments)?.map_vertices(&MeshValidation::default(), |p| {
        [p[0] * radii[0], p[1] * radii[1], p[2] * radii[2]]
    })
}

/// A closed cylinder of `radius` and `length` along z, centred at the origin.
pub fn cylinder_mesh(radius: f64, length: f64, segments: usize) -> Result<Mesh> {
    let h = length / 2.0;
    lathe(
        "cylinder",
        &[(0.0, -h), (radius, -h), (radius, h), (0.0, h)],
        segments,
    )
}

/// A capsule along z: a cylinder of `length` between the centres of two hemispheres of `radius`.
pub fn capsule_mesh(radius: f64, length: f64, segments: usize) -> Result<Mesh> {
    let rings = (segments / 4).max(2);
    let h = length / 2.0;
    let mut profile = Vec::new();
    for i in 0..=rings {
        let a = -PI / 2.0 + PI / 2.0 * i as f64 / rings as f64;
        profile.push((radius * a.cos(), -h + radius * a.sin()));
    }
    for i in 0..=rings {
        let a = PI / 2.0 * i as f64 / rings as f64;
        profile.push((radius * a.cos(), h + radius * a.sin()));
    }
    lathe("capsule", &profile, segments)
}

/// Revolves a profile `(r, z)` (bottom to top, first and last with `r = 0`) about the z axis.
fn lathe(name: &str, profile: &[(f64, f64)], segments: usize) -> Result<Mesh> {
    let segments = segments.max(3);
    let mut v = vec![[0.0, 0.0, profile[0].1]];
    let inner = &profile[1..profile.len() - 1];
    for &(r, z) in inner {
        for s in 0..segments {
            let a = 2.0 * PI * s as f64 / segments as f64;
            v.push([r * a.cos(), r * a.sin(), z]);
        }
    }
    let top = v.len() as u32;
    v.push([0.0, 0.0, profile[profile.len() - 1].1]);
    let ring = |i: usize, s: usize| (1 + i * segments + s % segments) as u32;
    let mut t = Vec::new();
    for s in 0..segments {
        t.push([0, ring(0, s + 1), ring(0, s)]);
        t.push([top, ring(inner.len() - 1, s), ring(inner.len() - 1, s + 1)]);
    }
    for i in 0..inner.len() - 1 {
        for s in 0..segments {
            t.push([ring(i, s), ring(i, s + 1), ring(i + 1, s + 1)]);
            t.push([ring(i, s), ring(i + 1, s + 1), ring(i + 1, s)]);
        }
    }
    convex(name, v, t)
}

/// Builds a convex mesh, orienting every triangle outward (its normal away from the vertex centroid).
fn convex(name: &str, v: Vec<Vec3>, mut t: Vec<[u32; 3]>) -> Result<Mesh> {
    let n = v.len() as f64;
    let c = v.iter().fold([0.0; 3], |a, p| {
        [a[0] + p[0] / n, a[1] + p[1] / n, a[2] + p[2] / n]
    });
    for tri in &mut t {
        let [a, b, d] = tri.map(|i| v[i as usize]);
        let normal = cross(sub(b, a), sub(d, a));
        if dot(normal, sub(a, c)) < 0.0 {
            tri.swap(1, 2);
        }
    }
    Mesh::new(name, v, t)
}
