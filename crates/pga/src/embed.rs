//! Embeddings of geometric objects into multivectors, and their extraction (GATr reference code:
//! `gatr/interface/`).
//!
//! Plane-based convention: planes are vectors, lines bivectors, points trivectors. Quaternions are
//! `(x, y, z, w)` in Hamilton convention (`ijk = -1`).

use crate::blade::{E0123, E123, SCALAR};
use crate::error::PgaError;
use crate::multivector::Multivector;
use crate::real::Real;

/// Below this magnitude of the homogeneous coordinate, [`extract_point`] divides by `+1e-3`
/// instead (GATr's clamp; the sign is not kept).
pub const POINT_W_CLAMP: f64 = 1e-3;

/// `s` on the scalar blade.
pub fn scalar<T: Real>(s: T) -> Multivector<T> {
    Multivector::basis(SCALAR, s)
}

/// The scalar component.
pub fn extract_scalar<T: Real>(x: &Multivector<T>) -> T {
    x[SCALAR]
}

/// `s` on the pseudoscalar `e0123` (invariant under SE(3), flips sign under reflections).
pub fn pseudoscalar<T: Real>(s: T) -> Multivector<T> {
    Multivector::basis(E0123, s)
}

/// The pseudoscalar component.
pub fn extract_pseudoscalar<T: Real>(x: &Multivector<T>) -> T {
    x[E0123]
}

/// The point `p` as the trivector `e123 - px e023 + py e013 - pz e012`.
pub fn point<T: Real>(p: [T; 3]) -> Multivector<T> {
    let mut x = Multivector::zero();
    x[14] = T::ONE;
    x[13] = -p[0];
    x[12] = p[1];
    x[11] = -p[2];
    x
}

/// The Euclidean point of a trivector: `(-x[13], x[12], -x[11]) / x[14]`.
///
/// As in GATr, a homogeneous coordinate with `|w| <= 1e-3` is replaced by `+1e-3` (so points at
/// infinity give large but finite coordinates); NaN propagates.
pub fn extract_point<T: Real>(x: &Multivector<T>) -> [T; 3] {
    let mut w = x[E123];
    if w.abs() <= T::from_f64(POINT_W_CLAMP) {
        w = T::from_f64(POINT_W_CLAMP);
    }
    [-x[13] / w, x[12] / w, -x[11] / w]
}

/// A direction `d` as the ideal point (point at infinity) `-dx e023 + dy e013 - dz e012`.
///
/// Translations leave it unchanged and rotations rotate it: the embedding for the grasp's
/// rotation columns and other free vectors.
pub fn direction<T: Real>(d: [T; 3]) -> Multivector<T> {
    let mut x = Multivector::zero();
    x[13] = -d[0];
    x[12] = d[1];
    x[11] = -d[2];
    x
}

/// The direction stored in the ideal part of a trivector (the inverse of [`direction`]).
///
/// For a reflected direction the twisted sandwich flips the sign, as it does for points'
/// homogeneous coordinate; callers that need the physical vector after an odd versor negate it.
pub fn extract_direction<T: Real>(x: &Multivector<T>) -> [T; 3] {
    [-x[13], x[12], -x[11]]
}

/// The oriented plane with normal `n` through the point `p`: `n1 e1 + n2 e2 + n3 e3 - (n . p) e0`.
pub fn plane<T: Real>(normal: [T; 3], through: [T; 3]) -> Multivector<T> {
    let mut x = Multivector::zero();
    x[2] = normal[0];
    x[3] = normal[1];
    x[4] = normal[2];
    x[1] = -(normal[0] * through[0] + normal[1] * through[1] + normal[2] * through[2]);
    x
}

/// The normal of an oriented plane, `x[2..5]`: translation-invariant, rotates with the data.
pub fn extract_plane_normal<T: Real>(x: &Multivector<T>) -> [T; 3] {
    [x[2], x[3], x[4]]
}

/// The reflection in the plane with normal `n` through `p`: the plane with its normal scaled to
/// unit length (so that it squares to 1 and acts as a versor). A zero or non-finite normal is an
/// error.
pub fn reflection<T: Real>(normal: [T; 3], through: [T; 3]) -> Result<Multivector<T>, PgaError> {
    let n2 = normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2];
    if !(n2.is_finite() && n2 > T::ZERO) {
        return Err(PgaError::Degenerate {
            what: "reflection",
            detail: format!("plane normal {normal:?} has no direction"),
        });
    }
    let inv = T::ONE / n2.sqrt();
    Ok(plane(normal.map(|v| v * inv), through))
}

/// The translation versor `T(t) = 1 - (t1 e01 + t2 e02 + t3 e03) / 2`.
pub fn translation<T: Real>(t: [T; 3]) -> Multivector<T> {
    let half = T::from_f64(0.5);
    let mut x = Multivector::zero();
    x[0] = T::ONE;
    x[5] = -t[0] * half;
    x[6] = -t[1] * half;
    x[7] = -t[2] * half;
    x
}

/// The translation of a pure translation versor: `-2 x[5..8] / x[0]`.
pub fn extract_translation<T: Real>(x: &Multivector<T>) -> [T; 3] {
    let two = T::from_f64(2.0);
    [-two * x[5] / x[0], -two * x[6] / x[0], -two * x[7] / x[0]]
}

/// The rotation versor of a unit quaternion `(qx, qy, qz, qw)`:
/// `qw - qz e12 + qy e13 - qx e23`. The quaternion is normalised first; a zero or
/// non-finite quaternion is an error.
pub fn rotation_from_quaternion<T: Real>(q: [T; 4]) -> Result<Multivector<T>, PgaError> {
    let n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    if !(n2.is_finite() && n2 > T::ZERO) {
        return Err(PgaError::Degenerate {
            what: "rotation from quaternion",
            detail: format!("quaternion {q:?} has no direction (norm^2 = {n2:?})"),
        });
    }
    let inv = T::ONE / n2.sqrt();
    let mut x = Multivector::zero();
    x[0] = q[3] * inv;
    x[8] = -q[2] * inv;
    x[9] = q[1] * inv;
    x[10] = -q[0] * inv;
    Ok(x)
}

/// The quaternion `(qx, qy, qz, qw)` of a rotation versor (inverse of [`rotation_from_quaternion`]).
pub fn extract_quaternion<T: Real>(x: &Multivector<T>) -> [T; 4] {
    [-x[10], x[9], -x[8], x[0]]
}

/// The rotation versor of a 3x3 rotation matrix (row-major `r[row][col]`), through the
/// quaternion (Shepperd's branch choice for accuracy).
///
/// Errors when the matrix is not orthonormal within `1e-4` or has determinant `-1` (a reflection:
/// build those with [`plane`] and [`crate::Versor::reflection`]).
pub fn rotation_from_matrix<T: Real>(r: [[T; 3]; 3]) -> Result<Multivector<T>, PgaError> {
    let m: [[f64; 3]; 3] = r.map(|row| row.map(|v| v.to_f64()));
    let mut worst: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let dot: f64 = (0..3).map(|k| m[k][i] * m[k][j]).sum();
            let target = if i == j { 1.0 } else { 0.0 };
            worst = worst.max((dot - target).abs());
        }
    }
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    let orthonormal = worst <= 1e-4;
    let proper = det > 0.0;
    if !orthonormal || !proper {
        return Err(PgaError::Degenerate {
            what: "rotation from matrix",
            detail: format!("not a rotation: |R^T R - I|_max = {worst:.3e}, det = {det:.6}"),
        });
    }
    let trace = m[0][0] + m[1][1] + m[2][2];
    let q = if trace > 0.0 {
        let s = (trace + 1.0).sqrt() * 2.0;
        [
            (m[2][1] - m[1][2]) / s,
            (m[0][2] - m[2][0]) / s,
            (m[1][0] - m[0][1]) / s,
            0.25 * s,
        ]
    } else if m[0][0] > m[1][1] && m[0][0] > m[2][2] {
        let s = (1.0 + m[0][0] - m[1][1] - m[2][2]).sqrt() * 2.0;
        [
            0.25 * s,
            (m[0][1] + m[1][0]) / s,
            (m[0][2] + m[2][0]) / s,
            (m[2][1] - m[1][2]) / s,
        ]
    } else if m[1][1] > m[2][2] {
        let s = (1.0 + m[1][1] - m[0][0] - m[2][2]).sqrt() * 2.0;
        [
            (m[0][1] + m[1][0]) / s,
            0.25 * s,
            (m[1][2] + m[2][1]) / s,
            (m[0][2] - m[2][0]) / s,
        ]
    } else {
        let s = (1.0 + m[2][2] - m[0][0] - m[1][1]).sqrt() * 2.0;
        [
            (m[0][2] + m[2][0]) / s,
            (m[1][2] + m[2][1]) / s,
            0.25 * s,
            (m[1][0] - m[0][1]) / s,
        ]
    };
    rotation_from_quaternion(q.map(T::from_f64))
}

/// The rotation matrix (row-major) of a unit quaternion `(qx, qy, qz, qw)`, Hamilton convention.
pub fn quaternion_to_matrix<T: Real>(q: [T; 4]) -> [[T; 3]; 3] {
    let [x, y, z, w] = q;
    let one = T::ONE;
    let two = T::from_f64(2.0);
    [
        [
            one - two * (y * y + z * z),
            two * (x * y - z * w),
            two * (x * z + y * w),
        ],
        [
            two * (x * y + z * w),
            one - two * (x * x + z * z),
            two * (y * z - x * w),
        ],
        [
            two * (x * z - y * w),
            two * (y * z + x * w),
            one - two * (x * x + y * y),
        ],
    ]
}
