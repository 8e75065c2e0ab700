//! `GraspNormaliser`: the map between a grasp `g = [t, r6, q]` in the object frame (metres,
//! radians) and the diffusion variable `x` the network sees.
//!
//! `x = [(t - c) / s, r6, 2 (q - lo) / (hi - lo) - 1]`, with `c` the object cloud's centroid and
//! `s` one rotation-invariant length (a scalar, not per-axis bounds: per-axis bounds would break
//! rotation equivariance). The cloud is mapped the same way, `p -> (p - c) / s`. Subtracting `c` is
//! exactly translation-equivariant, dividing by a scalar commutes with rotations, and the joint
//! map acts on invariant scalars only: the normalised problem has the same SE(3) symmetry.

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
        })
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
        let mut x = Vec::with_capacity(g.len());
        x.extend((0..3).map(|a| ((g[a] - centroid[a]) / s) as f32));
        x.extend(g[3..9].iter().map(|&v| v as f32));
        x.extend(
            g[9..]
                .iter()
                .zip(self.joint_lower.iter().zip(&self.joint_upper))
                .map(|(&q, (lo, hi))| (2.0 * (q - lo) / (hi - lo) - 1.0) as f32),
        );
        Ok(x)
    }

    /// `x` to `g` in the centroid frame (translation relative to `c`, metres).
    pub fn denormalise_centred(&self, x: &[f32]) -> Vec<f64> {
        let s = self.length_scale;
        let mut g = Vec::with_capacity(x.len());
        g.extend(x[..3].iter().map(|&v| v as f64 * s));
        g.extend(x[3..9].iter().map(|&v| v as f64));
        g.extend(
            x[9..]
                .iter()
                .zip(self.joint_lower.iter().zip(&self.joint_upper))
                .map(|(&v, (lo, hi))| lo + (v as f64 + 1.0) * (hi - lo) / 2.0),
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

    /// A sampled `x_0` to a grasp in the object frame: denormalised, the rotation columns
    /// re-orthonormalised with MultiDex's symmetric decoding, and the joints clamped to their
    /// limits.
    pub fn decode_sample(&self, x: &[f32], centroid: [f64; 3]) -> Vec<f64> {
        let mut g = self.denormalise(x, centroid);
        let r6: [f64; 6] = core::array::from_fn(|i| g[3 + i]);
        let r = hand::rot6d_to_matrix(&r6, hand::Rot6dDecoding::Symmetric);
        g[3..9].copy_from_slice(&hand::matrix_to_rot6d(&r));
        for (q, (lo, hi)) in g[9..]
            .iter_mut()
            .zip(self.joint_lower.iter().zip(&self.joint_upper))
        {
            *q = q.clamp(*lo, *hi);
        }
        g
    }

    /// `dg/dx`, the diagonal of the Jacobian: `[s; 3, 1; 6, (hi - lo) / 2; n]`. A gradient in `g`
    /// pulls back to `x` as `dL/dx = (dg/dx) dL/dg`.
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
