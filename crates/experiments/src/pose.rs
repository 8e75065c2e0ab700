//! Rigid transforms of objects and grasps, for the out-of-distribution pose experiment.
//!
//! A transform `T = (R, t)` maps an object point `p` to `R p + t`. A grasp `g = [t_h, r6, q]`
//! whose root sits at `(R_h, t_h)` in the object frame becomes `[R t_h + t, r6(R R_h), q]`: the
//! hand moves with the object and its joints stay as they are.

use hand::{matrix_to_rot6d, rot6d_to_matrix, Rot6dDecoding};
use rand::Rng;
use rand_distr::StandardNormal;

/// A proper rigid transform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidTransform {
    /// Row-major rotation matrix.
    pub r: [[f64; 3]; 3],
    pub t: [f64; 3],
}

impl RigidTransform {
    /// A rotation drawn uniformly from SO(3) (a normalised Gaussian quaternion, Shoemake) and a
    /// translation uniform in the cube `[-reach, reach]^3`.
    pub fn random<R: Rng + ?Sized>(rng: &mut R, reach: f64) -> Self {
        let mut q: [f64; 4] = [0.0; 4];
        loop {
            for v in q.iter_mut() {
                *v = rng.sample(StandardNormal);
            }
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if n > 1e-9 {
                q.iter_mut().for_each(|v| *v /= n);
                break;
            }
        }
        let [w, x, y, z] = q;
        let r = [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ];
        let t = std::array::from_fn(|_| rng.random_range(-reach..=reach));
        RigidTransform { r, t }
    }

    /// `R p + t`.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| (0..3).map(|k| self.r[i][k] * p[k]).sum::<f64>() + self.t[i])
    }

    /// The inverse `(R^T, -R^T t)`.
    pub fn inverse(&self) -> Self {
        let r: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| self.r[j][i]));
        let t = std::array::from_fn(|i| -(0..3).map(|k| r[i][k] * self.t[k]).sum::<f64>());
        RigidTransform { r, t }
    }

    /// The grasp carried along with the object (see the module doc).
    pub fn apply_grasp(&self, g: &[f64]) -> Vec<f64> {
        let mut out = g.to_vec();
        let root = self.apply([g[0], g[1], g[2]]);
        out[..3].copy_from_slice(&root);
        let r6: [f64; 6] = std::array::from_fn(|i| g[3 + i]);
        let rh = rot6d_to_matrix(&r6, Rot6dDecoding::Symmetric);
        let rr: [[f64; 3]; 3] = std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..3).map(|k| self.r[i][k] * rh[k][j]).sum())
        });
        out[3..9].copy_from_slice(&matrix_to_rot6d(&rr));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn random_transforms_are_proper_and_invert() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..50 {
            let t = RigidTransform::random(&mut rng, 0.3);
            let r = t.r;
            let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
                - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
                + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
            assert!((det - 1.0).abs() < 1e-12);
            let p = [0.1, -0.2, 0.05];
            let back = t.inverse().apply(t.apply(p));
            assert!((0..3).all(|i| (back[i] - p[i]).abs() < 1e-12));
            assert!(t.t.iter().all(|v| v.abs() <= 0.3));
        }
    }

    #[test]
    fn a_grasp_moves_with_the_object_and_back() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
        let t = RigidTransform::random(&mut rng, 0.2);
        let mut g = vec![0.0; 33];
        g[..9].copy_from_slice(&[0.05, -0.3, 0.1, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        g[9..]
            .iter_mut()
            .enumerate()
            .for_each(|(i, q)| *q = 0.01 * i as f64);
        let moved = t.apply_grasp(&g);
        assert_eq!(&moved[9..], &g[9..], "joints unchanged");
        let back = t.inverse().apply_grasp(&moved);
        for (a, b) in back.iter().zip(&g) {
            assert!((a - b).abs() < 1e-12, "{back:?} vs {g:?}");
        }
        let expected_root = t.apply([0.05, -0.3, 0.1]);
        assert!((0..3).all(|i| (moved[i] - expected_root[i]).abs() < 1e-12));
    }
}
