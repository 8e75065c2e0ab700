//! `GraspNormaliser`: the map between a grasp `g = [t, r6, q]` in the object frame (metres,
//! radians) and the diffusion variable `x` the network sees.
//!
//! `x = [(t + R o - c) / s, r6, 2 (q - lo) / (hi - lo) - 1]`, with `c` the object cloud's
//! centroid, `s` one rotation-invariant length (a scalar, not per-axis bounds: per-axis bounds
//! would break rotation equivariance) and `o` a fixed reference point in the hand's root frame,
//! so that the diffusion moves the point `t + R o` of the hand instead of its root. The cloud is
//! mapped the same way, `p -> (p - c) / s`. Subtracting `c` is exactly translation-equivariant,
//! `R o` rotates with the hand, dividing by a scalar commutes with rotations, and the joint map acts
//! on invariant scalars only: the normalised problem has the same SE(3) symmetry.
//!
//! `R o` is written in the raw 6D columns `a`, `b` as `o_1 a + o_2 b + o_3 (a x b)`, which equals
//! `R o` for a rotation and stays a polynomial (with an exact Jacobian) for the noisy columns
//! of `x_t`. The fitted `o` ([`GraspNormaliser::fit`]) is the point of the hand nearest to the
//! objects' centroids on average: for the ShadowHand data it lies 0.37 m from the root, between
//! the fingers, and it shrinks `s` from 0.216 m (root) to 0.026 m. At the root's scale an object
//! spans +-0.3 normalised units and 1 unit of translation error is 21.6 cm; at the reference
//! point's, +-2.7 units and 2.6 cm. Checkpoints written before `o` existed have `o = 0`.

use crate::error::{ModelError, Result};
use serde::{Deserialize, Serialize};

/// Grasp vector length `[t 3, r6 6, q n]` for `n` joints.
pub fn grasp_len(joints: usize) -> usize {
    9 + joints
}

/// The normalisation constants (saved with a checkpoint).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspNormaliser {
    /// `s`, metres.
    pub length_scale: f64,
    /// Joint lower limits `lo`.
    pub joint_lower: Vec<f64>,
    /// Joint upper limits `hi`.
    pub joint_upper: Vec<f64>,
    /// `o`, the reference point in the hand's root frame (metres).
    #[serde(default)]
    pub reference_offset: [f64; 3],
}

impl GraspNormaliser {
    /// A normaliser with scale `length_scale` and the hand's joint limits.
    pub fn new(length_scale: f64, limits: &hand::JointLimits) -> Result<Self> {
        if !(length_scale > 0.0 && length_scale.is_finite()) {
            return Err(ModelError::config(
                "length scale",
                format!("must be positive and finite, got {length_scale}"),
            ));
        }
        for (i, (lo, hi)) in limits.lower.iter().zip(&limits.upper).enumerate() {
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return Err(ModelError::config(
                    "joint limits",
                    format!("joint {i} needs finite limits lo < hi to normalise, got [{lo}, {hi}]"),
                ));
            }
        }
        Ok(Self {
            length_scale,
            joint_lower: limits.lower.clone(),
            joint_upper: limits.upper.clone(),
            reference_offset: [0.0; 3],
        })
    }

    /// Checks a normaliser read from a file by the conditions [`GraspNormaliser::new`] and
    /// [`GraspNormaliser::with_reference_offset`] impose.
    pub fn validate(&self) -> Result<()> {
        if self.joint_lower.len() != self.joint_upper.len() {
            return Err(ModelError::config(
                "joint limits",
                format!(
                    "{} lower and {} upper limits",
                    self.joint_lower.len(),
                    self.joint_upper.len()
                ),
            ));
        }
        let limits = hand::JointLimits {
            lower: self.joint_lower.clone(),
            upper: self.joint_upper.clone(),
        };
        GraspNormaliser::new(self.length_scale, &limits)?
            .with_reference_offset(self.reference_offset)
            .map(|_| ())
    }

    /// The normaliser with reference point `o` (metres, hand root frame).
    pub fn with_reference_offset(mut self, offset: [f64; 3]) -> Result<Self> {
        if offset.iter().any(|v| !v.is_finite()) {
            return Err(ModelError::config(
                "reference offset",
                format!("must be finite, got {offset:?}"),
            ));
        }
        self.reference_offset = offset;
        Ok(self)
    }

    /// Fits `o` and `s` to grasps given as `(t - c, r6)` pairs (translation about the object's
    /// centroid, 6D rotation), with the hand's `limits`: `o = -mean R^T (t - c)` minimises
    /// `mean |t + R o - c|^2`, and `s = sqrt(mean |t + R o - c|^2 / 3)`.
    pub fn fit(grasps: &[([f64; 3], [f64; 6])], limits: &hand::JointLimits) -> Result<Self> {
        if grasps.is_empty() {
            return Err(ModelError::config("normaliser", "no grasps to fit it from"));
        }
        let mut sum = [0.0; 3];
        for (d, r6) in grasps {
            let (a, b) = ([r6[0], r6[1], r6[2]], [r6[3], r6[4], r6[5]]);
            // R^T d: the dots of d with the columns a, b, a x b
            for (k, col) in [a, b, geom::vec3::cross(a, b)].into_iter().enumerate() {
                sum[k] -= geom::vec3::dot(col, *d);
            }
        }
        let offset = sum.map(|v| v / grasps.len() as f64);
        let unit = Self::new(1.0, limits)?.with_reference_offset(offset)?;
        let shifted: Vec<[f64; 3]> = grasps
            .iter()
            .map(|(d, r6)| geom::vec3::add(*d, unit.reference_shift(r6)))
            .collect();
        Self::new(Self::fit_length_scale(&shifted)?, limits)?.with_reference_offset(offset)
    }

    /// `o_1 a + o_2 b + o_3 (a x b)` for the 6D columns `r6 = [a, b]`: `R o` for a rotation.
    pub fn reference_shift(&self, r6: &[f64]) -> [f64; 3] {
        let o = self.reference_offset;
        let a = [r6[0], r6[1], r6[2]];
        let b = [r6[3], r6[4], r6[5]];
        let c = geom::vec3::cross(a, b);
        core::array::from_fn(|i| o[0] * a[i] + o[1] * b[i] + o[2] * c[i])
    }

    /// The rotation-invariant scale of a set of grasps about their objects' centroids:
    /// `s = sqrt(mean |t - c|^2 / 3)`, so that each normalised translation component has unit
    /// mean square.
    pub fn fit_length_scale(centred_translations: &[[f64; 3]]) -> Result<f64> {
        if centred_translations.is_empty() {
            return Err(ModelError::config(
                "length scale",
                "no grasps to fit it from",
            ));
        }
        let ms = centred_translations
            .iter()
            .map(|t| t.iter().map(|v| v * v).sum::<f64>())
            .sum::<f64>()
            / (3 * centred_translations.len()) as f64;
        let s = ms.sqrt();
        if !(s > 0.0 && s.is_finite()) {
            return Err(ModelError::config(
                "length scale",
                format!("the translations give a degenerate scale {s}"),
            ));
        }
        Ok(s)
    }

    /// Number of joints.
    pub fn joints(&self) -> usize {
        self.joint_lower.len()
    }

    /// `g` (object frame) to `x`, about the centroid `c`.
    pub fn normalise(&self, g: &[f64], centroid: [f64; 3]) -> Result<Vec<f32>> {
        self.check(g, "grasp")?;
        let s = self.length_scale;
        let shift = self.reference_shift(&g[3..9]);
        let mut x = Vec::with_capacity(g.len());
        x.extend((0..3).map(|a| ((g[a] + shift[a] - centroid[a]) / s) as f32));
        x.extend(g[3..9].iter().map(|&v| v as f32));
        x.extend(
            g[9..]
                .iter()
                .zip(self.joint_lower.iter().zip(&self.joint_upper))
                .map(|(&q, (lo, hi))| (2.0 * (q - lo) / (hi - lo) - 1.0) as f32),
        );
        Ok(x)
    }

    /// `x` to `g` in the centroid frame (translation relative to `c`, metres), with `R o` from the
    /// raw columns of `x`.
    pub fn denormalise_centred<T: Copy + Into<f64>>(&self, x: &[T]) -> Vec<f64> {
        let s = self.length_scale;
        let r6: Vec<f64> = x[3..9].iter().map(|&v| v.into()).collect();
        let shift = self.reference_shift(&r6);
        let mut g = Vec::with_capacity(x.len());
        g.extend((0..3).map(|a| x[a].into() * s - shift[a]));
        g.extend(r6);
        g.extend(
            x[9..]
                .iter()
                .zip(self.joint_lower.iter().zip(&self.joint_upper))
                .map(|(&v, (lo, hi))| lo + (v.into() + 1.0) * (hi - lo) / 2.0),
        );
        g
    }

    /// `x` to `g` in the object frame.
    pub fn denormalise(&self, x: &[f32], centroid: [f64; 3]) -> Vec<f64> {
        let mut g = self.denormalise_centred(x);
        for a in 0..3 {
            g[a] += centroid[a];
        }
        g
    }

    /// A sampled `x_0` to a grasp in the object frame: the rotation columns re-orthonormalised
    /// with MultiDex's symmetric decoding, the root placed so that the reference point
    /// `t + R o` is where `x_0` puts it, and the joints clamped to their limits.
    pub fn decode_sample(&self, x: &[f32], centroid: [f64; 3]) -> Vec<f64> {
        let mut g = self.denormalise(x, centroid);
        let r6: [f64; 6] = core::array::from_fn(|i| g[3 + i]);
        let r = hand::rot6d_to_matrix(&r6, hand::Rot6dDecoding::Symmetric);
        let (raw, orth) = (self.reference_shift(&r6), hand::matrix_to_rot6d(&r));
        let exact = self.reference_shift(&orth);
        for a in 0..3 {
            g[a] += raw[a] - exact[a];
        }
        g[3..9].copy_from_slice(&orth);
        for (q, (lo, hi)) in g[9..]
            .iter_mut()
            .zip(self.joint_lower.iter().zip(&self.joint_upper))
        {
            *q = q.clamp(*lo, *hi);
        }
        g
    }

    /// A gradient `dL/dg` at the normalised grasp `x` pulled back to `dL/dx = (dg/dx)^T dL/dg`.
    /// With `t = s x_t - o_1 a - o_2 b - o_3 (a x b)` (centroid frame):
    /// `dL/dx_t = s dL/dt`, `dL/da = dL/da|_g - o_1 dL/dt - o_3 b x dL/dt`,
    /// `dL/db = dL/db|_g - o_2 dL/dt - o_3 dL/dt x a`, joints scaled by `(hi - lo) / 2`.
    pub fn pullback<T: Copy + Into<f64>>(&self, x: &[T], grad: &[f64]) -> Vec<f64> {
        let jac = self.jacobian_diagonal();
        let mut out: Vec<f64> = grad.iter().zip(&jac).map(|(g, j)| g * j).collect();
        let o = self.reference_offset;
        let gt = [grad[0], grad[1], grad[2]];
        let a = [x[3], x[4], x[5]].map(Into::into);
        let b = [x[6], x[7], x[8]].map(Into::into);
        let (bg, ga) = (geom::vec3::cross(b, gt), geom::vec3::cross(gt, a));
        for i in 0..3 {
            out[3 + i] -= o[0] * gt[i] + o[2] * bg[i];
            out[6 + i] -= o[1] * gt[i] + o[2] * ga[i];
        }
        out
    }

    /// `dg/dx` on its diagonal: `[s; 3, 1; 6, (hi - lo) / 2; n]` (the translation's dependence on
    /// the rotation columns through `R o` is off the diagonal: [`Self::pullback`] has it).
    pub fn jacobian_diagonal(&self) -> Vec<f64> {
        let mut d = vec![self.length_scale; 3];
        d.extend([1.0; 6]);
        d.extend(
            self.joint_lower
                .iter()
                .zip(&self.joint_upper)
                .map(|(lo, hi)| (hi - lo) / 2.0),
        );
        d
    }

    /// A cloud point to the network frame: `(p - c) / s`.
    pub fn normalise_point(&self, p: [f64; 3], centroid: [f64; 3]) -> [f32; 3] {
        core::array::from_fn(|a| ((p[a] - centroid[a]) / self.length_scale) as f32)
    }

    fn check(&self, g: &[f64], what: &str) -> Result<()> {
        let d = grasp_len(self.joints());
        if g.len() != d {
            return Err(ModelError::shape(
                what,
                format!("{d} floats"),
                g.len().to_string(),
            ));
        }
        if let Some(i) = g.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::NonFinite {
                what: what.into(),
                detail: format!("index {i} is {}", g[i]),
            });
        }
        Ok(())
    }
}

/// The centroid of a point cloud.
pub fn centroid(points: &[[f64; 3]]) -> [f64; 3] {
    let n = points.len().max(1) as f64;
    points.iter().fold([0.0; 3], |a, p| {
        [a[0] + p[0] / n, a[1] + p[1] / n, a[2] + p[2] / n]
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn limits(n: usize) -> hand::JointLimits {
        hand::JointLimits {
            lower: vec![-0.5; n],
            upper: vec![1.5; n],
        }
    }

    /// A normaliser of scale `s` for `n` joints with reference point `o`.
    fn offset_normaliser(s: f64, n: usize, o: [f64; 3]) -> GraspNormaliser {
        GraspNormaliser::new(s, &limits(n))
            .and_then(|g| g.with_reference_offset(o))
            .unwrap()
    }

    /// A random rotation's 6D columns (Gram-Schmidt of two random vectors).
    fn random_r6(r: &mut ChaCha8Rng) -> [f64; 6] {
        let v: [f64; 6] = core::array::from_fn(|_| r.random_range(-1.0..1.0));
        let m = hand::rot6d_to_matrix(&v, hand::Rot6dDecoding::GramSchmidt);
        hand::matrix_to_rot6d(&m)
    }

    fn grasp(r: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
        let mut g: Vec<f64> = (0..3).map(|_| r.random_range(-0.3..0.3)).collect();
        g.extend(random_r6(r));
        g.extend((0..n).map(|_| r.random_range(-0.4..1.4)));
        g
    }

    #[test]
    fn the_reference_point_moves_and_comes_back() {
        let mut r = ChaCha8Rng::seed_from_u64(3);
        let norm = offset_normaliser(0.05, 4, [0.01, -0.02, 0.3]);
        let c = [0.1, 0.2, -0.3];
        for _ in 0..20 {
            let g = grasp(&mut r, 4);
            let x = norm.normalise(&g, c).unwrap();
            // x_t is the reference point t + R o about c, over s
            let m = hand::rot6d_to_matrix(
                &g[3..9].try_into().unwrap(),
                hand::Rot6dDecoding::GramSchmidt,
            );
            for a in 0..3 {
                let ro: f64 = (0..3).map(|k| m[a][k] * norm.reference_offset[k]).sum();
                let want = (g[a] + ro - c[a]) / 0.05;
                assert!((f64::from(x[a]) - want).abs() < 1e-4, "{} vs {want}", x[a]);
            }
            for back in [norm.denormalise(&x, c), norm.decode_sample(&x, c)] {
                for (u, v) in back.iter().zip(&g) {
                    assert!((u - v).abs() < 1e-5, "{u} vs {v}");
                }
            }
        }
    }

    /// `pullback` against central differences of `w . g(x)` (`g` is quadratic in `x`, so central
    /// differences are exact up to rounding).
    #[test]
    fn pullback_is_the_transposed_jacobian() {
        let mut r = ChaCha8Rng::seed_from_u64(4);
        let norm = offset_normaliser(0.05, 3, [0.04, -0.02, 0.3]);
        let c = [0.0, 0.1, 0.2];
        for _ in 0..5 {
            let x: Vec<f32> = (0..12).map(|_| r.random_range(-1.0..1.0)).collect();
            let w: Vec<f64> = (0..12).map(|_| r.random_range(-1.0..1.0)).collect();
            let f = |x: &[f32]| -> f64 {
                norm.denormalise(x, c)
                    .iter()
                    .zip(&w)
                    .map(|(g, w)| g * w)
                    .sum()
            };
            let got = norm.pullback(&x, &w);
            for i in 0..12 {
                let h = 1.0 / 64.0;
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[i] += h;
                xm[i] -= h;
                let fd = (f(&xp) - f(&xm)) / f64::from(xp[i] - xm[i]);
                assert!(
                    (fd - got[i]).abs() < 1e-6,
                    "component {i}: {fd} vs {}",
                    got[i]
                );
            }
        }
    }

    /// Grasps built around a known reference point: `t = c + d - R o` with small random `d`.
    #[test]
    fn fit_recovers_the_reference_point() {
        let mut r = ChaCha8Rng::seed_from_u64(5);
        let o = [0.03, -0.01, 0.35];
        let norm0 = offset_normaliser(1.0, 2, o);
        let grasps: Vec<([f64; 3], [f64; 6])> = (0..2000)
            .map(|_| {
                let r6 = random_r6(&mut r);
                let ro = norm0.reference_shift(&r6);
                let d: [f64; 3] = core::array::from_fn(|_| r.random_range(-0.02..0.02));
                (core::array::from_fn(|a| d[a] - ro[a]), r6)
            })
            .collect();
        let fit = GraspNormaliser::fit(&grasps, &limits(2)).unwrap();
        for (u, v) in fit.reference_offset.iter().zip(&o) {
            assert!((u - v).abs() < 2e-3, "{:?} vs {o:?}", fit.reference_offset);
        }
        // d is uniform on [-0.02, 0.02]: rms 0.02 / sqrt(3)
        let rms = 0.02 / 3f64.sqrt();
        assert!(
            (fit.length_scale - rms).abs() < 0.1 * rms,
            "{}",
            fit.length_scale
        );
        assert!(GraspNormaliser::fit(&[], &limits(2)).is_err());
        assert!(norm0.with_reference_offset([f64::NAN, 0.0, 0.0]).is_err());
    }
}
