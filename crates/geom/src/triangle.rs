//! Per-triangle geometry: closest point and signed solid angle.

use crate::vec3::{add, cross, dot, norm, scale, sub, Vec3};

/// The point of triangle `(a, b, c)` closest to `p` (Ericson, *Real-Time Collision Detection*, 5.1.5:
/// Voronoi regions of the vertices, then of the edges, else the projection onto the face).
pub fn closest_point_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return add(a, scale(ab, v));
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return add(a, scale(ac, w));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return add(b, scale(sub(c, b), w));
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    add(a, add(scale(ab, v), scale(ac, w)))
}

/// Signed solid angle of triangle `(a, b, c)` seen from `p` (Van Oosterom & Strackee 1983):
/// with `x = a - p`, `y = b - p`, `z = c - p`,
/// `Ω = 2 atan2(x · (y × z), |x||y||z| + (x·y)|z| + (y·z)|x| + (z·x)|y|)`.
/// Positive when `p` is behind the triangle (on the side opposite its normal `(b - a) × (c - a)`),
/// so a closed outward-oriented surface sums to `4π` at interior points.
pub fn solid_angle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f64 {
    let x = sub(a, p);
    let y = sub(b, p);
    let z = sub(c, p);
    let (lx, ly, lz) = (norm(x), norm(y), norm(z));
    let numerator = dot(x, cross(y, z));
    let denominator = lx * ly * lz + dot(x, y) * lz + dot(y, z) * lx + dot(z, x) * ly;
    2.0 * numerator.atan2(denominator)
}
