//! The 6D rotation representation of MultiDex: the first two columns of the rotation matrix,
//! `r = [R00 R10 R20, R01 R11 R21]`, and its decoding back to a rotation.

use geom::vec3::{add, cross, dot, norm, scale, sub, Vec3};

use crate::pose::Mat3;

/// Floor of `|v|` in the normalisation `n(v) = v / max(|v|, 1e-8)` (GenDexGrasp utils/rot6d.py).
const NORM_FLOOR: f64 = 1e-8;

/// How a 6D vector is turned into a rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Rot6dDecoding {
    /// MultiDex / GenDexGrasp `robust_compute_rotation_matrix_from_ortho6d`, symmetric in the two columns:
    /// `x = n(a)`, `y = n(b)`, `m = n(x + y)`, `o = n(x - y)`, `x' = n(m + o)`, `y' = n(m - o)`, `z = n(x' × y')`.
    #[default]
    Symmetric,
    /// Gram-Schmidt: `x = n(a)`, `z = n(x × b)`, `y = z × x`.
    GramSchmidt,
}

/// Encodes a rotation as its first two columns `[R00, R10, R20, R01, R11, R21]`.
pub fn matrix_to_rot6d(r: &Mat3) -> [f64; 6] {
    [r[0][0], r[1][0], r[2][0], r[0][1], r[1][1], r[2][1]]
}

/// Decodes a 6D vector (two columns, not necessarily orthonormal) with the chosen method; columns `[x y z]`.
pub fn rot6d_to_matrix(r6: &[f64; 6], decoding: Rot6dDecoding) -> Mat3 {
    let a = [r6[0], r6[1], r6[2]];
    let b = [r6[3], r6[4], r6[5]];
    let (x, y, z) = match decoding {
        Rot6dDecoding::Symmetric => {
            let x = normalized(a);
            let y = normalized(b);
            let m = normalized(add(x, y));
            let o = normalized(sub(x, y));
            let x = normalized(add(m, o));
            let y = normalized(sub(m, o));
            (x, y, normalized(cross(x, y)))
        }
        Rot6dDecoding::GramSchmidt => {
            let x = normalized(a);
            let z = normalized(cross(x, b));
            (x, cross(z, x), z)
        }
    };
    columns(x, y, z)
}

/// The decoded rotation and its derivatives `∂R/∂r_k`, `k = 0..6`, by the chain rule through every
/// step of the decoding: `∂n(v) = (I - n nᵀ) ∂v / |v|` and `∂(x × y) = ∂x × y + x × ∂y`.
pub fn rot6d_with_jacobian(r6: &[f64; 6], decoding: Rot6dDecoding) -> (Mat3, [Mat3; 6]) {
    let a = [r6[0], r6[1], r6[2]];
    let b = [r6[3], r6[4], r6[5]];
    let mut ja = [[0.0; 6]; 3];
    let mut jb = [[0.0; 6]; 3];
    for i in 0..3 {
        ja[i][i] = 1.0;
        jb[i][i + 3] = 1.0;
    }
    let ((x, jx), (y, jy), (z, jz)) = match decoding {
        Rot6dDecoding::Symmetric => {
            let (x, jx) = normalize_with_jacobian(a, &ja);
            let (y, jy) = normalize_with_jacobian(b, &jb);
            let (m, jm) = normalize_with_jacobian(add(x, y), &jac_add(&jx, &jy, 1.0));
            let (o, jo) = normalize_with_jacobian(sub(x, y), &jac_add(&jx, &jy, -1.0));
            let (x, jx) = normalize_with_jacobian(add(m, o), &jac_add(&jm, &jo, 1.0));
            let (y, jy) = normalize_with_jacobian(sub(m, o), &jac_add(&jm, &jo, -1.0));
            let c = cross_with_jacobian((x, &jx), (y, &jy));
            let z = normalize_with_jacobian(c.0, &c.1);
            ((x, jx), (y, jy), z)
        }
        Rot6dDecoding::GramSchmidt => {
            let (x, jx) = normalize_with_jacobian(a, &ja);
            let c = cross_with_jacobian((x, &jx), (b, &jb));
            let (z, jz) = normalize_with_jacobian(c.0, &c.1);
            let y = cross_with_jacobian((z, &jz), (x, &jx));
            ((x, jx), y, (z, jz))
        }
    };
    let r = columns(x, y, z);
    let mut dr = [[[0.0; 3]; 3]; 6];
    for (k, d) in dr.iter_mut().enumerate() {
        for i in 0..3 {
            d[i] = [jx[i][k], jy[i][k], jz[i][k]];
        }
    }
    (r, dr)
}

type Jac = [[f64; 6]; 3];

fn cross_with_jacobian((x, jx): (Vec3, &Jac), (y, jy): (Vec3, &Jac)) -> (Vec3, Jac) {
    let mut j = [[0.0; 6]; 3];
    for k in 0..6 {
        let dx = [jx[0][k], jx[1][k], jx[2][k]];
        let dy = [jy[0][k], jy[1][k], jy[2][k]];
        let d = add(cross(dx, y), cross(x, dy));
        for (i, row) in j.iter_mut().enumerate() {
            row[k] = d[i];
        }
    }
    (cross(x, y), j)
}

fn jac_add(a: &Jac, b: &Jac, sign: f64) -> Jac {
    let mut out = *a;
    for i in 0..3 {
        for k in 0..6 {
            out[i][k] += sign * b[i][k];
        }
    }
    out
}

fn normalize_with_jacobian(v: Vec3, jv: &Jac) -> (Vec3, Jac) {
    let len = norm(v);
    if len <= NORM_FLOOR {
        let mut j = *jv;
        j.iter_mut().flatten().for_each(|e| *e /= NORM_FLOOR);
        return (scale(v, 1.0 / NORM_FLOOR), j);
    }
    let n = scale(v, 1.0 / len);
    let mut j = [[0.0; 6]; 3];
    for k in 0..6 {
        let dv = [jv[0][k], jv[1][k], jv[2][k]];
        let proj = dot(n, dv);
        for i in 0..3 {
            j[i][k] = (dv[i] - n[i] * proj) / len;
        }
    }
    (n, j)
}

fn normalized(v: Vec3) -> Vec3 {
    scale(v, 1.0 / norm(v).max(NORM_FLOOR))
}

fn columns(x: Vec3, y: Vec3, z: Vec3) -> Mat3 {
    [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]
}
