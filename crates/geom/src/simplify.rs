//! Mesh simplification by vertex clustering (Rossignac & Borrel, "Multi-resolution 3D approximations
//! for rendering complex scenes", 1993): vertices are binned on a uniform grid, each occupied cell is
//! replaced by the mean of its vertices, and triangles that lose a corner to a merge (two corners in one
//! cell) are dropped, as are duplicates. The grid is the finest one (found by bisection on the number
//! of cells along the longest side) whose result has at most the requested number of triangles.

use std::collections::{HashMap, HashSet};

use crate::mesh::Aabb;
use crate::vec3::Vec3;

/// Cells along the longest side tried at most.
const MAX_CELLS: u32 = 4096;

/// A mesh as positions and triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct TriangleSoup {
    pub positions: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

/// The mesh simplified to at most `max_triangles` triangles (returned unchanged, minus unused
/// vertices, when it already has no more). The coarsest grid tried has 2 cells along the longest side,
/// which leaves at most 56 distinct triangles, so budgets below that may be exceeded.
pub fn cluster_vertices(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    max_triangles: usize,
) -> TriangleSoup {
    if triangles.len() <= max_triangles {
        return compact(positions, triangles);
    }
    let mut bounds = Aabb::empty();
    for t in triangles {
        for &v in t {
            bounds.grow(positions[v as usize]);
        }
    }
    let longest = bounds
        .extent()
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .max(1e-12);
    let (mut lo, mut hi) = (2u32, MAX_CELLS);
    let mut best = cluster(positions, triangles, &bounds, longest / lo as f64);
    while lo < hi {
        let mid = lo + (hi - lo).div_ceil(2);
        let soup = cluster(positions, triangles, &bounds, longest / mid as f64);
        if soup.triangles.len() <= max_triangles {
            best = soup;
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    best
}

/// One clustering pass on cubic cells of side `size` anchored at `bounds.min`.
fn cluster(positions: &[Vec3], triangles: &[[u32; 3]], bounds: &Aabb, size: f64) -> TriangleSoup {
    let size = size.max(1e-12);
    let cell_of = |p: Vec3| -> [u64; 3] {
        [0, 1, 2].map(|k| ((p[k] - bounds.min[k]) / size).max(0.0) as u64)
    };
    let mut cell_ids: HashMap<[u64; 3], u32> = HashMap::new();
    let mut sums: Vec<(Vec3, f64)> = Vec::new();
    let mut vertex_cluster = vec![u32::MAX; positions.len()];
    for t in triangles {
        for &v in t {
            if vertex_cluster[v as usize] != u32::MAX {
                continue;
            }
            let p = positions[v as usize];
            let next = cell_ids.len() as u32;
            let id = *cell_ids.entry(cell_of(p)).or_insert(next);
            if id as usize == sums.len() {
                sums.push(([0.0; 3], 0.0));
            }
            let s = &mut sums[id as usize];
            for (acc, c) in s.0.iter_mut().zip(p) {
                *acc += c;
            }
            s.1 += 1.0;
            vertex_cluster[v as usize] = id;
        }
    }
    let mut seen = HashSet::new();
    let mut kept = Vec::new();
    for t in triangles {
        let c = t.map(|v| vertex_cluster[v as usize]);
        if c[0] == c[1] || c[1] == c[2] || c[0] == c[2] {
            continue;
        }
        let mut key = c;
        key.sort_unstable();
        if seen.insert(key) {
            kept.push(c);
        }
    }
    let means: Vec<Vec3> = sums.iter().map(|(s, n)| s.map(|x| x / n)).collect();
    compact(&means, &kept)
}

/// Drops vertices no triangle uses, keeping the others in their order.
fn compact(positions: &[Vec3], triangles: &[[u32; 3]]) -> TriangleSoup {
    let mut used = vec![false; positions.len()];
    for t in triangles {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut index = vec![0u32; positions.len()];
    let mut out = Vec::new();
    for (i, p) in positions.iter().enumerate() {
        if used[i] {
            index[i] = out.len() as u32;
            out.push(*p);
        }
    }
    TriangleSoup {
        positions: out,
        triangles: triangles
            .iter()
            .map(|t| t.map(|v| index[v as usize]))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere() -> crate::Mesh {
        crate::primitives::sphere_mesh(0.05, 64).expect("sphere")
    }

    #[test]
    fn a_sphere_shrinks_to_the_budget_and_stays_on_its_surface() {
        let m = sphere();
        assert!(m.triangles().len() > 3000);
        let soup = cluster_vertices(m.vertices(), m.triangles(), 800);
        assert!(soup.triangles.len() <= 800, "{}", soup.triangles.len());
        assert!(soup.triangles.len() >= 200, "{}", soup.triangles.len());
        // cluster means of points on a sphere lie slightly inside it, never outside
        for p in &soup.positions {
            let r = crate::vec3::norm(*p);
            assert!(r <= 0.05 + 1e-12 && r > 0.045, "{r}");
        }
        // indices are in range and every vertex is used
        let mut used = vec![false; soup.positions.len()];
        for t in &soup.triangles {
            for &v in t {
                used[v as usize] = true;
            }
        }
        assert!(used.iter().all(|u| *u));
    }

    #[test]
    fn orientation_survives_so_the_enclosed_volume_is_close() {
        let m = sphere();
        let soup = cluster_vertices(m.vertices(), m.triangles(), 1500);
        let simplified = crate::Mesh::new("s", soup.positions, soup.triangles).expect("mesh");
        let (v0, v1) = (m.volume(), simplified.volume());
        assert!((v1 - v0).abs() / v0 < 0.05, "{v0} {v1}");
    }

    #[test]
    fn small_meshes_pass_through() {
        let m = crate::primitives::box_mesh([0.1, 0.2, 0.3]).expect("box");
        let soup = cluster_vertices(m.vertices(), m.triangles(), 100);
        assert_eq!(soup.triangles.len(), 12);
        assert_eq!(soup.positions.len(), 8);
    }
}
