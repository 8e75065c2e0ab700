//! Triangle meshes: validation on construction, bounds, area, volume, watertightness, a content hash.

use std::collections::HashMap;

use sha2::{Digest, Sha256};

use crate::error::{GeomError, Result};
use crate::vec3::{add, cross, dot, norm, scale, sub, Vec3};

/// What to do with degenerate triangles (zero area or a repeated vertex index).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DegeneratePolicy {
    /// Drop collapsed ones (a repeated index or coincident corners) and count them in
    /// [`MeshReport::dropped_degenerate`]; keep zero-area slivers with three distinct corners, which can
    /// close T-junction cracks (counted in [`MeshReport::zero_area`]); refuse when every triangle is degenerate.
    Drop,
    /// Refuse the mesh when it has any.
    Reject,
}

/// Validation applied to every mesh constructed or loaded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshValidation {
    /// Largest allowed bounding-box extent in metres; larger suggests millimetres. `f64::INFINITY` disables it.
    pub max_extent: f64,
    /// Treatment of degenerate triangles.
    pub degenerate: DegeneratePolicy,
    /// A triangle whose area is below `area_epsilon * extent^2` counts as degenerate.
    pub area_epsilon: f64,
}

impl Default for MeshValidation {
    /// Objects: at most 10 m across, degenerate triangles dropped.
    fn default() -> Self {
        MeshValidation {
            max_extent: 10.0,
            degenerate: DegeneratePolicy::Drop,
            area_epsilon: 1e-14,
        }
    }
}

impl MeshValidation {
    /// Like the default, but any degenerate triangle is an error.
    pub fn strict() -> Self {
        MeshValidation {
            degenerate: DegeneratePolicy::Reject,
            ..Self::default()
        }
    }
}

/// What validation found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MeshReport {
    /// Collapsed triangles removed under [`DegeneratePolicy::Drop`].
    pub dropped_degenerate: usize,
    /// Zero-area slivers with distinct corners that were kept.
    pub zero_area: usize,
}

/// An indexed triangle mesh in metres. Triangles are counter-clockwise seen from outside
/// (the outward normal is `(v1 - v0) × (v2 - v0)`), which is what the winding-number sign assumes.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    name: String,
    vertices: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    report: MeshReport,
}

/// Axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (min = +inf, max = -inf), the identity of [`Aabb::grow`].
    pub fn empty() -> Self {
        Aabb {
            min: [f64::INFINITY; 3],
            max: [f64::NEG_INFINITY; 3],
        }
    }

    /// Enlarges the box to contain `p`.
    pub fn grow(&mut self, p: Vec3) {
        for (k, &c) in p.iter().enumerate() {
            self.min[k] = self.min[k].min(c);
            self.max[k] = self.max[k].max(c);
        }
    }

    /// `max - min`.
    pub fn extent(&self) -> Vec3 {
        sub(self.max, self.min)
    }

    /// `(min + max) / 2`.
    pub fn center(&self) -> Vec3 {
        scale(add(self.min, self.max), 0.5)
    }

    /// Squared distance from `p` to the box (0 inside).
    pub fn distance_squared(&self, p: Vec3) -> f64 {
        p.iter()
            .enumerate()
            .map(|(k, &c)| {
                let d = (self.min[k] - c).max(0.0).max(c - self.max[k]);
                d * d
            })
            .sum()
    }
}

/// Watertightness as an edge count: a closed, consistently oriented 2-manifold has every
/// undirected edge shared by exactly two triangles that traverse it in opposite directions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Watertightness {
    /// Edges used by exactly one triangle (holes).
    pub boundary_edges: usize,
    /// Edges used by more than two triangles.
    pub non_manifold_edges: usize,
    /// Edges used twice in the same direction (orientation flips).
    pub inconsistent_edges: usize,
}

impl Watertightness {
    /// True when there are no boundary, non-manifold or inconsistently oriented edges.
    pub fn is_watertight(&self) -> bool {
        self.boundary_edges == 0 && self.non_manifold_edges == 0 && self.inconsistent_edges == 0
    }
}

impl Mesh {
    /// Builds and validates a mesh with the default validation. `name` appears in every error (use the file path).
    pub fn new(
        name: impl Into<String>,
        vertices: Vec<Vec3>,
        triangles: Vec<[u32; 3]>,
    ) -> Result<Self> {
        Self::with_validation(name, vertices, triangles, &MeshValidation::default())
    }

    /// Builds a mesh, refusing empty meshes, non-finite vertices, out-of-range indices, absurd extents,
    /// and degenerate triangles according to `validation`.
    pub fn with_validation(
        name: impl Into<String>,
        vertices: Vec<Vec3>,
        triangles: Vec<[u32; 3]>,
        validation: &MeshValidation,
    ) -> Result<Self> {
        let name = name.into();
        if vertices.is_empty() || triangles.is_empty() {
            return Err(GeomError::Empty {
                name,
                vertices: vertices.len(),
                triangles: triangles.len(),
            });
        }
        if let Some((index, v)) = vertices
            .iter()
            .enumerate()
            .find(|(_, v)| v.iter().any(|c| !c.is_finite()))
        {
            return Err(GeomError::NonFinite {
                name,
                index,
                value: *v,
            });
        }
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&v) = tri.iter().find(|&&v| v as usize >= vertices.len()) {
                return Err(GeomError::IndexOutOfRange {
                    name,
                    triangle: t,
                    vertex: v as usize,
                    vertex_count: vertices.len(),
                });
            }
        }
        let mut bounds = Aabb::empty();
        for &tri in &triangles {
            for v in tri {
                bounds.grow(vertices[v as usize]);
            }
        }
        let extent = bounds.extent().iter().fold(0.0f64, |a, &b| a.max(b));
        if extent > validation.max_extent {
            return Err(GeomError::AbsurdExtent {
                name,
                extent,
                limit: validation.max_extent,
            });
        }
        let min_area = validation.area_epsilon * extent * extent;
        // collapsed: a repeated index or two coincident corners (no topology, no area)
        let collapsed = |t: &[u32; 3]| {
            let p = t.map(|i| vertices[i as usize]);
            t[0] == t[1]
                || t[1] == t[2]
                || t[0] == t[2]
                || p[0] == p[1]
                || p[1] == p[2]
                || p[0] == p[2]
        };
        let flat = |t: &[u32; 3]| {
            let p = t.map(|i| vertices[i as usize]);
            triangle_area(p[0], p[1], p[2]) <= min_area
        };
        let degenerate: Vec<usize> = (0..triangles.len())
            .filter(|&t| collapsed(&triangles[t]) || flat(&triangles[t]))
            .collect();
        let total = triangles.len();
        if !degenerate.is_empty()
            && (validation.degenerate == DegeneratePolicy::Reject || degenerate.len() == total)
        {
            return Err(GeomError::Degenerate {
                name,
                count: degenerate.len(),
                total,
                first: degenerate[0],
            });
        }
        let before = triangles.len();
        let triangles: Vec<[u32; 3]> = triangles.into_iter().filter(|t| !collapsed(t)).collect();
        let dropped = before - triangles.len();
        let report = MeshReport {
            dropped_degenerate: dropped,
            zero_area: degenerate.len() - dropped,
        };
        Ok(Mesh {
            name,
            vertices,
            triangles,
            report,
        })
    }

    /// The name given at construction (the file path for loaded meshes).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Vertex positions (metres).
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }

    /// Triangles as vertex indices, counter-clockwise from outside.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// What validation removed.
    pub fn report(&self) -> MeshReport {
        self.report
    }

    /// The three corners of triangle `t`.
    #[inline]
    pub fn triangle(&self, t: usize) -> [Vec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.vertices[a as usize],
            self.vertices[b as usize],
            self.vertices[c as usize],
        ]
    }

    /// Bounding box of the vertices used by triangles.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::empty();
        for tri in &self.triangles {
            for &v in tri {
                b.grow(self.vertices[v as usize]);
            }
        }
        b
    }

    /// Total surface area `Σ |(v1 - v0) × (v2 - v0)| / 2`.
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.triangle(t);
                triangle_area(a, b, c)
            })
            .sum()
    }

    /// Enclosed volume by the divergence theorem, `Σ v0 · (v1 × v2) / 6`; meaningful only when watertight.
    pub fn volume(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.triangle(t);
                dot(a, cross(b, c)) / 6.0
            })
            .sum()
    }

    /// Outward unit normal of triangle `t`, `n = (v1 - v0) × (v2 - v0) / |...|`.
    pub fn face_normal(&self, t: usize) -> Vec3 {
        let [a, b, c] = self.triangle(t);
        crate::vec3::normalize(cross(sub(b, a), sub(c, a)))
    }

    /// Edge statistics after welding vertices that coincide to 1e-8 m (STL files are triangle soups;
    /// the tolerance is trimesh's, so the verdicts agree with the objects table).
    pub fn watertightness(&self) -> Watertightness {
        let mut weld: HashMap<[i64; 3], u32> = HashMap::new();
        let ids: Vec<u32> = self
            .vertices
            .iter()
            .map(|v| {
                let key = v.map(|c| (c * 1e8).round() as i64);
                let next = weld.len() as u32;
                *weld.entry(key).or_insert(next)
            })
            .collect();
        let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
        for tri in &self.triangles {
            for k in 0..3 {
                let a = ids[tri[k] as usize];
                let b = ids[tri[(k + 1) % 3] as usize];
                *directed.entry((a, b)).or_insert(0) += 1;
            }
        }
        let mut w = Watertightness {
            boundary_edges: 0,
            non_manifold_edges: 0,
            inconsistent_edges: 0,
        };
        for (&(a, b), &n_ab) in &directed {
            let n_ba = directed.get(&(b, a)).copied().unwrap_or(0);
            if (a, b) > (b, a) && n_ba > 0 {
                continue; // counted from the other direction
            }
            match n_ab + n_ba {
                1 => w.boundary_edges += 1,
                2 if n_ab == 1 => {}
                2 => w.inconsistent_edges += 1,
                _ => w.non_manifold_edges += 1,
            }
        }
        w
    }

    /// True when [`Mesh::watertightness`] finds no open, non-manifold or flipped edge.
    pub fn is_watertight(&self) -> bool {
        self.watertightness().is_watertight()
    }

    /// SHA-256 of the vertex coordinates and triangle indices (little-endian), as lowercase hex.
    /// Two meshes with the same geometry and order hash alike regardless of their names.
    pub fn content_hash(&self) -> String {
        let mut h = Sha256::new();
        h.update((self.vertices.len() as u64).to_le_bytes());
        for v in &self.vertices {
            for c in v {
                h.update(c.to_le_bytes());
            }
        }
        h.update((self.triangles.len() as u64).to_le_bytes());
        for t in &self.triangles {
            for i in t {
                h.update(i.to_le_bytes());
            }
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// The mesh with every vertex mapped by `f` (e.g. a rigid transform or a unit change), revalidated.
    pub fn map_vertices(
        &self,
        validation: &MeshValidation,
        f: impl Fn(Vec3) -> Vec3,
    ) -> Result<Mesh> {
        Mesh::with_validation(
            self.name.clone(),
            self.vertices.iter().map(|&v| f(v)).collect(),
            self.triangles.clone(),
            validation,
        )
    }

    /// The mesh with its triangles' orientation reversed (inward normals become outward).
    pub fn flipped(&self) -> Mesh {
        Mesh {
            triangles: self.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect(),
            ..self.clone()
        }
    }
}

/// Area of the triangle `(a, b, c)`: `|(b - a) × (c - a)| / 2`.
#[inline]
pub fn triangle_area(a: Vec3, b: Vec3, c: Vec3) -> f64 {
    0.5 * norm(cross(sub(b, a), sub(c, a)))
}
