//! Mass properties of a solid bounded by a triangle mesh (uniform density), and the eigen
//! decomposition of a symmetric 3x3 matrix that turns its second moment into principal axes.
//!
//! Each triangle `(a, b, c)` spans a tetrahedron with a reference point `o`; with `p_i` its corners
//! relative to `o` (`p_0 = 0`), the tetrahedron's signed volume is `V = p_1 · (p_2 × p_3) / 6`, its
//! first moment `∫ x dV = V (p_1 + p_2 + p_3) / 4` and its second moment
//! `∫ x xᵀ dV = V / 20 (Σ p_i p_iᵀ + s sᵀ)` with `s = p_1 + p_2 + p_3` (Tonon, "Explicit exact formulas
//! for the 3-D tetrahedron inertia tensor", J. Math. Stat. 2004). Summed over a closed, outward mesh
//! they are the solid's integrals whatever `o` is. The reference point is the surface's
//! area-weighted centroid, which moves with the mesh, so even the integrals of an open mesh (whose
//! sums depend on `o`) are the same for every placement of it.

use crate::mesh::Mesh;
use crate::vec3::{add, cross, dot, norm, scale, sub, Vec3};

/// A symmetric 3x3 matrix, row-major.
pub type Sym3 = [[f64; 3]; 3];

/// Volume, centre of mass and second moment of the solid a mesh bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Enclosed volume (m^3), positive for an outward mesh (an inside-out mesh gives the same
    /// properties with its volume's sign flipped back).
    pub volume: f64,
    /// Centre of mass (uniform density).
    pub centroid: Vec3,
    /// `∫ (x - c)(x - c)ᵀ dV` about the centroid (m^5); the inertia tensor per unit density is
    /// `tr(M) I - M`.
    pub second_moment: Sym3,
}

impl MassProperties {
    /// The mass properties of `mesh` (see the module docs). `None` when its volume is zero or
    /// not finite (a flat or open-and-flat mesh bounds no solid).
    pub fn of(mesh: &Mesh) -> Option<MassProperties> {
        let o = surface_centroid(mesh)?;
        let mut volume = 0.0;
        let mut first = [0.0; 3];
        let mut second = [[0.0; 3]; 3];
        for t in 0..mesh.triangles().len() {
            let [a, b, c] = mesh.triangle(t).map(|v| sub(v, o));
            let v = dot(a, cross(b, c)) / 6.0;
            let s = add(add(a, b), c);
            volume += v;
            first = add(first, scale(s, v / 4.0));
            for (i, row) in second.iter_mut().enumerate() {
                for (j, m) in row.iter_mut().enumerate() {
                    *m += v / 20.0 * (a[i] * a[j] + b[i] * b[j] + c[i] * c[j] + s[i] * s[j]);
                }
            }
        }
        if !volume.is_finite() || volume == 0.0 {
            return None;
        }
        let local = scale(first, 1.0 / volume);
        let centroid = add(o, local);
        // about the centroid: M_c = M_o - V d dᵀ with d the centroid relative to o; both integrals
        // flip sign with the orientation, so dividing by the volume's sign makes them outward
        let sign = volume.signum();
        let mut second_moment = [[0.0; 3]; 3];
        for (i, row) in second_moment.iter_mut().enumerate() {
            for (j, m) in row.iter_mut().enumerate() {
                *m = sign * (second[i][j] - volume * local[i] * local[j]);
            }
        }
        Some(MassProperties {
            volume: volume.abs(),
            centroid,
            second_moment,
        })
    }
}

/// The area-weighted centroid of the mesh surface; `None` for a mesh of zero area.
fn surface_centroid(mesh: &Mesh) -> Option<Vec3> {
    let mut area = 0.0;
    let mut sum = [0.0; 3];
    for t in 0..mesh.triangles().len() {
        let [a, b, c] = mesh.triangle(t);
        let w = norm(cross(sub(b, a), sub(c, a))) / 2.0;
        area += w;
        sum = add(sum, scale(add(add(a, b), c), w / 3.0));
    }
    (area > 0.0 && area.is_finite()).then(|| scale(sum, 1.0 / area))
}

/// Eigenvalues (descending) and unit eigenvectors (`vectors[k]` belongs to `values[k]`) of a
/// symmetric matrix, by cyclic Jacobi rotations to machine precision.
pub fn symmetric_eigen(m: &Sym3) -> ([f64; 3], [Vec3; 3]) {
    let mut a = *m;
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..64 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        let diag = a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2);
        if off <= f64::EPSILON * f64::EPSILON * diag || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            // the rotation in the (p, q) plane that zeroes a[p][q] (Golub and Van Loan, 8.5.2)
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for row in a.iter_mut() {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (row_p, row_q) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * row_p[k] - s * row_q[k];
                a[q][k] = s * row_p[k] + c * row_q[k];
            }
            for row in v.iter_mut() {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| a[j][j].total_cmp(&a[i][i]));
    let values = order.map(|k| a[k][k]);
    let vectors = order.map(|k| [v[0][k], v[1][k], v[2][k]]);
    (values, vectors)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives;

    #[test]
    fn a_box_has_the_analytic_moments() {
        let (a, b, c) = (0.1, 0.06, 0.04);
        let mesh = primitives::box_mesh([a / 2.0, b / 2.0, c / 2.0]).unwrap();
        let shifted = mesh
            .map_vertices(&Default::default(), |v| add(v, [1.0, -2.0, 0.5]))
            .unwrap();
        let m = MassProperties::of(&shifted).unwrap();
        let v = a * b * c;
        assert!((m.volume - v).abs() < 1e-15);
        for (k, want) in [1.0, -2.0, 0.5].iter().enumerate() {
            assert!((m.centroid[k] - want).abs() < 1e-12);
        }
        // ∫ x² dV over a box of side a is V a² / 12
        let expect = [a * a, b * b, c * c].map(|s| v * s / 12.0);
        for (i, row) in m.second_moment.iter().enumerate() {
            for (j, got) in row.iter().enumerate() {
                let want = if i == j { expect[i] } else { 0.0 };
                assert!((got - want).abs() < 1e-16, "{i}{j}");
            }
        }
    }

    #[test]
    fn eigenvectors_diagonalise() {
        let m = [[4.0, 1.0, -0.5], [1.0, 3.0, 0.25], [-0.5, 0.25, 1.0]];
        let (values, vectors) = symmetric_eigen(&m);
        assert!(values[0] >= values[1] && values[1] >= values[2]);
        for (value, vector) in values.iter().zip(&vectors) {
            let mv: Vec3 = std::array::from_fn(|i| (0..3).map(|j| m[i][j] * vector[j]).sum());
            for (got, v) in mv.iter().zip(vector) {
                assert!((got - value * v).abs() < 1e-12);
            }
            assert!((norm(*vector) - 1.0).abs() < 1e-12);
        }
        let trace: f64 = values.iter().sum();
        assert!((trace - 8.0).abs() < 1e-12);
    }
}
