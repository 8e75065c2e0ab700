//! `GraspEmbedding`: the noisy grasp `x_t` and the time `t` as GATr tokens (DESIGN.md
//! "Embedding"), in the normalised centroid frame of [`crate::normalise`].
//!
//! The root token carries seven multivector channels: the position `p` as the PGA point `P(p)`,
//! the two rotation columns `a`, `b` and their cross product `a x b` as oriented planes through `p`
//! (GATr's "two-vec" pose) and as directions (ideal points), and as scalars the 24 normalised joints, a sinusoidal embedding of
//! `t` and a one-hot token index. Optional keypoint tokens add the hand's fingertips and palm from
//! forward kinematics of `x_t` as points. Under a rotation `R` applied to the scene every
//! multivector rotates and every scalar stays, which is what makes the denoiser equivariant.
//!
//! `a x b` is what lets the network tell a right hand from its mirror image: under a reflection
//! `M` the re-embedded physical columns `M a`, `M b` have the cross product `-M (a x b)`, which no
//! E(3) action on the other inputs produces. Without it the network was measured to be
//! mirror-equivariant on re-embedded inputs (relative error 1.6e-5, i.e. float noise) even with
//! the pseudoscalar channel.

use crate::error::{ModelError, Result};
use crate::normalise::{grasp_len, GraspNormaliser};
use candle_core::{DType, Device, Tensor};
use hand::{HandModel, LinkPoint};
use pga::{embed, Multivector};
use std::sync::Arc;

/// Multivector channels of a grasp token.
pub const GRASP_MV_CHANNELS: usize = 7;

/// Links whose origins are the keypoint tokens (ShadowHand names; links absent from a hand are
/// skipped).
pub const KEYPOINT_LINKS: [&str; 6] = [
    "palm", "thdistal", "ffdistal", "mfdistal", "rfdistal", "lfdistal",
];

/// The grasp tokens of a batch: `mv [B, N, 5, 16]`, `s [B, N, S_in]`.
#[derive(Clone, Debug)]
pub struct GraspTokens {
    pub mv: Tensor,
    pub s: Tensor,
}

/// `a x b`.
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Builds [`GraspTokens`] from normalised noisy grasps.
#[derive(Clone, Debug)]
pub struct GraspEmbedding {
    joints: usize,
    time_dim: usize,
    steps: usize,
    keypoints: Option<(Arc<HandModel>, Vec<LinkPoint>, GraspNormaliser)>,
}

impl GraspEmbedding {
    /// An embedding for `joints` joints, `time_dim` time features over `steps` diffusion steps,
    /// with keypoint tokens when `keypoints` gives the hand and the normaliser.
    pub fn new(
        joints: usize,
        time_dim: usize,
        steps: usize,
        keypoints: Option<(Arc<HandModel>, GraspNormaliser)>,
    ) -> Result<Self> {
        if !time_dim.is_multiple_of(2) || time_dim == 0 {
            return Err(ModelError::config(
                "time embedding",
                format!("time_dim must be even and positive, got {time_dim}"),
            ));
        }
        let keypoints = match keypoints {
            None => None,
            Some((hand, norm)) => {
                if hand.dof() != joints || norm.joints() != joints {
                    return Err(ModelError::config(
                        "keypoints",
                        format!(
                            "hand has {} joints, normaliser {}, model {joints}",
                            hand.dof(),
                            norm.joints()
                        ),
                    ));
                }
                let points: Vec<LinkPoint> = KEYPOINT_LINKS
                    .iter()
                    .filter_map(|n| hand.link_index(n))
                    .map(|link| LinkPoint {
                        link,
                        local: [0.0; 3],
                    })
                    .collect();
                if points.is_empty() {
                    return Err(ModelError::config(
                        "keypoints",
                        format!(
                            "hand {} has none of the links {KEYPOINT_LINKS:?}",
                            hand.name()
                        ),
                    ));
                }
                Some((hand, points, norm))
            }
        };
        Ok(Self {
            joints,
            time_dim,
            steps,
            keypoints,
        })
    }

    /// Tokens per grasp: the root plus the keypoints.
    pub fn tokens(&self) -> usize {
        1 + self.keypoints.as_ref().map_or(0, |k| k.1.len())
    }

    /// Scalar channels per token: joints, time features, token one-hot.
    pub fn scalar_channels(&self) -> usize {
        self.joints + self.time_dim + self.tokens()
    }

    /// `[sin(t w_i), cos(t w_i)]`, `w_i = 1000^(-i / (d / 2))` with `t` scaled to `[0, 1000)`.
    pub fn time_features(&self, t: usize) -> Vec<f32> {
        let half = self.time_dim / 2;
        let tt = t as f64 * 1000.0 / self.steps.max(1) as f64;
        let mut out = Vec::with_capacity(self.time_dim);
        for i in 0..half {
            let w = (-(1000f64.ln()) * i as f64 / half as f64).exp();
            out.push((tt * w).sin() as f32);
        }
        for i in 0..half {
            let w = (-(1000f64.ln()) * i as f64 / half as f64).exp();
            out.push((tt * w).cos() as f32);
        }
        out
    }

    /// Tokens of the flat batch `x [B * (9 + n)]` (normalised, centroid frame) at steps `t [B]`.
    pub fn embed(
        &self,
        x: &[f32],
        t: &[usize],
        dtype: DType,
        device: &Device,
    ) -> Result<GraspTokens> {
        let d = grasp_len(self.joints);
        let b = t.len();
        if x.len() != b * d {
            return Err(ModelError::shape(
                "noisy grasps",
                format!("{b} x {d} floats"),
                x.len().to_string(),
            ));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::NonFinite {
                what: "noisy grasps".into(),
                detail: format!("grasp {} component {}", i / d, i % d),
            });
        }
        if let Some(&bad) = t.iter().find(|&&t| t >= self.steps) {
            return Err(ModelError::config(
                "diffusion step",
                format!("{bad} is not below T = {}", self.steps),
            ));
        }
        let keypoints = self.keypoint_positions(x, b)?;
        let n = self.tokens();
        let sc = self.scalar_channels();
        let mut mv = vec![0f32; b * n * GRASP_MV_CHANNELS * 16];
        let mut s = vec![0f32; b * n * sc];
        for (i, g) in x.chunks_exact(d).enumerate() {
            let p = [g[0], g[1], g[2]].map(f64::from);
            let a = [g[3], g[4], g[5]].map(f64::from);
            let c = [g[6], g[7], g[8]].map(f64::from);
            let axb = cross(a, c);
            let root: [Multivector<f64>; GRASP_MV_CHANNELS] = [
                embed::point(p),
                embed::plane(a, p),
                embed::plane(c, p),
                embed::plane(axb, p),
                embed::direction(a),
                embed::direction(c),
                embed::direction(axb),
            ];
            let time = self.time_features(t[i]);
            for k in 0..n {
                let tok = i * n + k;
                let base = tok * GRASP_MV_CHANNELS * 16;
                if k == 0 {
                    for (ch, m) in root.iter().enumerate() {
                        for (j, v) in m.coeffs().iter().enumerate() {
                            mv[base + ch * 16 + j] = *v as f32;
                        }
                    }
                } else {
                    let kp = keypoints[i * (n - 1) + k - 1];
                    for (j, v) in embed::point(kp).coeffs().iter().enumerate() {
                        mv[base + j] = *v as f32;
                    }
                }
                let sb = tok * sc;
                s[sb..sb + self.joints].copy_from_slice(&g[9..]);
                s[sb + self.joints..sb + self.joints + self.time_dim].copy_from_slice(&time);
                s[sb + self.joints + self.time_dim + k] = 1.0;
            }
        }
        let mv = Tensor::from_vec(mv, (b, n, GRASP_MV_CHANNELS, 16), device)?.to_dtype(dtype)?;
        let s = Tensor::from_vec(s, (b, n, sc), device)?.to_dtype(dtype)?;
        Ok(GraspTokens { mv, s })
    }

    /// Keypoints in the normalised frame, `[B * K]` (empty without keypoints).
    fn keypoint_positions(&self, x: &[f32], b: usize) -> Result<Vec<[f64; 3]>> {
        let Some((hand, points, norm)) = &self.keypoints else {
            return Ok(Vec::new());
        };
        let d = grasp_len(self.joints);
        let flat: Vec<f64> = x
            .chunks_exact(d)
            .flat_map(|g| norm.denormalise_centred(g))
            .collect();
        debug_assert_eq!(flat.len(), b * d);
        let pts = hand.points_batch(&flat, points)?;
        let s = norm.length_scale;
        Ok(pts.into_iter().map(|p| p.map(|v| v / s)).collect())
    }
}
