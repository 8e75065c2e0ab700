//! Exact queries against a triangle mesh through a bounding volume hierarchy: closest point, unsigned
//! and signed distance, and the fast generalised winding number that gives the sign.

use std::f64::consts::PI;

use crate::mesh::{Aabb, Mesh};
use crate::triangle::{closest_point_on_triangle, solid_angle};
use crate::vec3::{add, cross, dot, norm, scale, sub, Vec3};

const LEAF_SIZE: usize = 4;
/// Far-field criterion of the fast winding number: a node is treated as a dipole when the query
/// point is farther than `BETA` times the node's radius from its centre.
const BETA: f64 = 3.0;

#[derive(Debug, Clone)]
struct Node {
    bounds: Aabb,
    /// Leaf: first triangle and count (`count > 0`); inner (`count == 0`): the two child node indices.
    start: u32,
    count: u32,
    right: u32,
    /// `Σ_t A_t n_t`, the node's vector area.
    vector_area: Vec3,
    /// Area-weighted centroid of the node's triangles.
    center: Vec3,
    /// Largest distance from `center` to the node's bounding box corners.
    radius: f64,
}

/// The closest surface point to a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestPoint {
    /// The closest point on the surface.
    pub point: Vec3,
    /// Unsigned distance `|p - point|`.
    pub distance: f64,
    /// Index of the triangle (in the mesh's order) that holds the closest point.
    pub triangle: usize,
    /// Outward unit normal of that triangle.
    pub normal: Vec3,
}

/// The signed distance at a point and its gradient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignedDistance {
    /// Negative inside, positive outside (metres).
    pub distance: f64,
    /// `∇d = sign · (p - q) / |p - q|` with `q` the closest point (the face normal when `p` is on the surface).
    pub gradient: Vec3,
    /// The closest surface point `q`.
    pub closest: Vec3,
}

/// The triangle nearest a sweep's last query ([`MeshQuery::closest_point_hinted`]); empty at first.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NearestHint(Option<u32>);

/// A mesh with a BVH for exact distance and inside/outside queries. Thread-safe for concurrent queries.
#[derive(Debug, Clone)]
pub struct MeshQuery {
    corners: Vec<[Vec3; 3]>,
    normals: Vec<Vec3>,
    original: Vec<u32>,
    nodes: Vec<Node>,
}

impl MeshQuery {
    /// Builds the BVH (median split on the longest axis of the centroid bounds, leaves of at most 4 triangles).
    pub fn new(mesh: &Mesh) -> Self {
        let n = mesh.triangles().len();
        let tri: Vec<[Vec3; 3]> = (0..n).map(|t| mesh.triangle(t)).collect();
        let centroid: Vec<Vec3> = tri
            .iter()
            .map(|[a, b, c]| scale(add(add(*a, *b), *c), 1.0 / 3.0))
            .collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut nodes = vec![];
        build(&tri, &centroid, &mut order, 0, n, &mut nodes);
        let corners: Vec<[Vec3; 3]> = order.iter().map(|&t| tri[t as usize]).collect();
        let normals = order
            .iter()
            .map(|&t| mesh.face_normal(t as usize))
            .collect();
        MeshQuery {
            corners,
            normals,
            original: order,
            nodes,
        }
    }

    /// The closest point of the surface to `p` (exact).
    pub fn closest_point(&self, p: Vec3) -> ClosestPoint {
        self.closest_point_hinted(p, &mut NearestHint::default())
    }

    /// [`Self::closest_point`], its search bounded from the start by the distance to the triangle
    /// nearest the previous query of `hint`, which it then remembers: a sweep over neighbouring
    /// points (a grid row) prunes most of the hierarchy. The minimum is the same (exactly: the
    /// same triangle's distance by the same arithmetic, or an equal one on a tie).
    pub fn closest_point_hinted(&self, p: Vec3, hint: &mut NearestHint) -> ClosestPoint {
        let mut best_d2 = f64::INFINITY;
        let mut best = (p, 0usize);
        if let Some(t) = hint
            .0
            .map(|t| t as usize)
            .filter(|&t| t < self.corners.len())
        {
            let [a, b, c] = self.corners[t];
            let q = closest_point_on_triangle(p, a, b, c);
            let e = sub(p, q);
            best_d2 = dot(e, e);
            best = (q, t);
        }
        let mut stack = Vec::with_capacity(64);
        stack.push((0usize, self.nodes[0].bounds.distance_squared(p)));
        while let Some((i, d2)) = stack.pop() {
            if d2 >= best_d2 {
                continue;
            }
            let node = &self.nodes[i];
            if node.count > 0 {
                let s = node.start as usize;
                for t in s..s + node.count as usize {
                    let [a, b, c] = self.corners[t];
                    let q = closest_point_on_triangle(p, a, b, c);
                    let e = sub(p, q);
                    let qd2 = dot(e, e);
                    if qd2 < best_d2 {
                        best_d2 = qd2;
                        best = (q, t);
                    }
                }
            } else {
                let (l, r) = (node.start as usize, node.right as usize);
                let dl = self.nodes[l].bounds.distance_squared(p);
                let dr = self.nodes[r].bounds.distance_squared(p);
                // push the farther child first so the nearer one is visited first
                if dl < dr {
                    stack.push((r, dr));
                    stack.push((l, dl));
                } else {
                    stack.push((l, dl));
                    stack.push((r, dr));
                }
            }
        }
        hint.0 = Some(best.1 as u32);
        ClosestPoint {
            point: best.0,
            distance: best_d2.sqrt(),
            triangle: self.original[best.1] as usize,
            normal: self.normals[best.1],
        }
    }

    /// The generalised winding number `w(p) = Σ_t Ω_t(p) / 4π` (Jacobson et al. 2013), evaluated with
    /// the hierarchical dipole approximation of Barill et al. 2018: a node far from `p` contributes
    /// `(c - p) · N / (4π |c - p|³)` (centre `c`, vector area `N`), near nodes are opened, leaves are exact.
    /// `w ≈ 1` inside a closed outward-oriented surface, `0` outside, and it degrades gracefully for
    /// open or non-manifold meshes (a box without one face gives `5/6` at its centre).
    pub fn winding_number(&self, p: Vec3) -> f64 {
        let mut sum = 0.0;
        let mut stack = Vec::with_capacity(64);
        stack.push(0usize);
        while let Some(i) = stack.pop() {
            let node = &self.nodes[i];
            let d = sub(node.center, p);
            let dist = norm(d);
            if dist > BETA * node.radius {
                sum += dot(d, node.vector_area) / (4.0 * PI * dist * dist * dist);
            } else if node.count > 0 {
                let s = node.start as usize;
                for t in s..s + node.count as usize {
                    let [a, b, c] = self.corners[t];
                    sum += solid_angle(p, a, b, c) / (4.0 * PI);
                }
            } else {
                stack.push(node.start as usize);
                stack.push(node.right as usize);
            }
        }
        sum
    }

    /// True when `|w(p)| > 1/2` (inside; the absolute value also accepts inward-oriented meshes).
    pub fn is_inside(&self, p: Vec3) -> bool {
        self.winding_number(p).abs() > 0.5
    }

    /// Exact signed distance (negative inside) with its gradient.
    pub fn signed_distance(&self, p: Vec3) -> SignedDistance {
        self.signed_distance_hinted(p, &mut NearestHint::default())
    }

    /// [`Self::signed_distance`] with the closest-point search of [`Self::closest_point_hinted`].
    pub fn signed_distance_hinted(&self, p: Vec3, hint: &mut NearestHint) -> SignedDistance {
        let cp = self.closest_point_hinted(p, hint);
        let sign = if self.is_inside(p) { -1.0 } else { 1.0 };
        let gradient = if cp.distance > 1e-12 {
            scale(sub(p, cp.point), sign / cp.distance)
        } else {
            cp.normal
        };
        SignedDistance {
            distance: sign * cp.distance,
            gradient,
            closest: cp.point,
        }
    }
}

fn build(
    tri: &[[Vec3; 3]],
    centroid: &[Vec3],
    order: &mut [u32],
    start: usize,
    end: usize,
    nodes: &mut Vec<Node>,
) -> usize {
    let index = nodes.len();
    let mut bounds = Aabb::empty();
    let mut cbounds = Aabb::empty();
    let mut vector_area = [0.0; 3];
    let mut weighted = [0.0; 3];
    let mut area = 0.0;
    for &t in &order[start..end] {
        let [a, b, c] = tri[t as usize];
        for v in [a, b, c] {
            bounds.grow(v);
        }
        cbounds.grow(centroid[t as usize]);
        let va = scale(cross(sub(b, a), sub(c, a)), 0.5);
        let ta = norm(va);
        vector_area = add(vector_area, va);
        weighted = add(weighted, scale(centroid[t as usize], ta));
        area += ta;
    }
    let center = if area > 0.0 {
        scale(weighted, 1.0 / area)
    } else {
        bounds.center()
    };
    let mut radius: f64 = 0.0;
    for k in 0..8 {
        let corner = [
            if k & 1 == 0 {
                bounds.min[0]
            } else {
                bounds.max[0]
            },
            if k & 2 == 0 {
                bounds.min[1]
            } else {
                bounds.max[1]
            },
            if k & 4 == 0 {
                bounds.min[2]
            } else {
                bounds.max[2]
            },
        ];
        radius = radius.max(norm(sub(corner, center)));
    }
    nodes.push(Node {
        bounds,
        start: start as u32,
        count: (end - start) as u32,
        right: 0,
        vector_area,
        center,
        radius,
    });
    if end - start <= LEAF_SIZE {
        return index;
    }
    let ext = cbounds.extent();
    let axis = if ext[0] >= ext[1] && ext[0] >= ext[2] {
        0
    } else if ext[1] >= ext[2] {
        1
    } else {
        2
    };
    let mid = (start + end) / 2;
    order[start..end].select_nth_unstable_by(mid - start, |&x, &y| {
        centroid[x as usize][axis].total_cmp(&centroid[y as usize][axis])
    });
    let left = build(tri, centroid, order, start, mid, nodes);
    let right = build(tri, centroid, order, mid, end, nodes);
    nodes[index].count = 0;
    nodes[index].start = left as u32;
    nodes[index].right = right as u32;
    index
}
