//! `GraspEmbedding`: the noisy grasp `x_t` and the time `t` as GATr tokens, in the
//! normalised centroid frame of [`crate::normalise`].
//!
//! The root token carries seven multivector channels: the position `p` as the PGA point `P(p)`,
//! the two rotation columns `a`, `b` and their cross product `a x b` as oriented planes through `p`
//! (GATr's "two-vec" pose) and as directions (ideal points), and as scalars the 24 normalised joints, a sinusoidal embedding of
//! `t` and a one-hot token index. Optional keypoint tokens add the hand's fingertips and palm from
//! forward kinematics of `x_t` as points. Under a rotation `R` applied to the scene every
//! multivector rotates and every scalar stays, which is what makes the denoiser equivariant.
//!
//! Surface features (optional, on the keypoint tokens): for keypoint `k` at `p_k` the nearest
//! point `n_k` of the object cloud, as the point `P(n_k)` (channel 1), the offset `p_k - n_k` as a
//! direction (channel 2) and the distance `|p_k - n_k|` as one more scalar. Nearest points move
//! with the scene, offsets rotate and distances stay, so these too are equivariant (up to ties
//! between equidistant cloud points). They hand the decoder the hand-object gap that its
//! cross-attention otherwise has to find: a small model without them predicted the noise of
//! `x_t` for an object and for the same object at half its size to within 0.2% at t >= 10
//! (`docs/results/README.md`, "object sensitivity").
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

/// Builds [`GraspTokens`] from normalised noisy grasps.
#[derive(Clone, Debug)]
pub struct GraspEmbedding {
    joints: usize,
    time_dim: usize,
    steps: usize,
    keypoints: Option<(Arc<HandModel>, Vec<LinkPoint>, GraspNormaliser)>,
    surface: bool,
}

/// The point of `cloud` nearest to `p` and its distance (`cloud` not empty).
fn nearest(cloud: &[[f32; 3]], p: [f64; 3]) -> ([f64; 3], f64) {
    let mut best = (f64::INFINITY, [0.0; 3]);
    for q in cloud {
        let q = q.map(f64::from);
        let d2 = (0..3).map(|a| (q[a] - p[a]).powi(2)).sum::<f64>();
        if d2 < best.0 {
            best = (d2, q);
        }
    }
    (best.1, best.0.sqrt())
}

impl GraspEmbedding {
    /// An embedding for `joints` joints, `time_dim` time features over `steps` diffusion steps,
    /// with keypoint tokens when `keypoints` gives the hand and the normaliser, and surface
    /// features on them when `surface`.
    pub fn new(
        joints: usize,
        time_dim: usize,
        steps: usize,
        keypoints: Option<(Arc<HandModel>, GraspNormaliser)>,
        surface: bool,
    ) -> Result<Self> {
        if surface && keypoints.is_none() {
            return Err(ModelError::config(
                "surface features",
                "they ride on the keypoint tokens: enable keypoints",
            ));
        }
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
            surface,
        })
    }

    /// Tokens per grasp: the root plus the keypoints.
    pub fn tokens(&self) -> usize {
        1 + self.keypoints.as_ref().map_or(0, |k| k.1.len())
    }

    /// Scalar channels per token: joints, time features, token one-hot, and the surface
    /// distance when surface features are on.
    pub fn scalar_channels(&self) -> usize {
        self.joints + self.time_dim + self.tokens() + usize::from(self.surface)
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

    /// Tokens of the flat batch `x [B * (9 + n)]` (normalised, centroid frame) at steps `t [B]`;
    /// `cloud` is the object's normalised cloud, needed with surface features.
    pub fn embed(
        &self,
        x: &[f32],
        t: &[usize],
        cloud: Option<&[[f32; 3]]>,
        dtype: DType,
        device: &Device,
    ) -> Result<GraspTokens> {
        let cloud = match (self.surface, cloud) {
            (false, _) => None,
            (true, Some(c)) if !c.is_empty() => Some(c),
            (true, _) => {
                return Err(ModelError::config(
                    "surface features",
                    "need the object's point cloud (none or an empty one given)",
                ))
            }
        };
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
            let axb = geom::vec3::cross(a, c);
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
                    let mut channels = vec![embed::point(kp)];
                    if let Some(cloud) = cloud {
                        let (near, dist) = nearest(cloud, kp);
                        channels.push(embed::point(near));
                        channels.push(embed::direction(core::array::from_fn(|a| kp[a] - near[a])));
                        s[tok * sc + sc - 1] = dist as f32;
                    }
                    for (ch, m) in channels.iter().enumerate() {
                        for (j, v) in m.coeffs().iter().enumerate() {
                            mv[base + ch * 16 + j] = *v as f32;
                        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::normalise::GraspNormaliser;

    fn embedding(surface: bool) -> (GraspEmbedding, usize) {
        let hand = Arc::new(HandModel::shadowhand().unwrap());
        let norm = GraspNormaliser::new(0.1, hand.limits()).unwrap();
        let joints = hand.dof();
        let e = GraspEmbedding::new(joints, 8, 100, Some((hand, norm)), surface).unwrap();
        (e, joints)
    }

    /// With a one-point cloud `q` every keypoint's nearest point is `q`: channel 1 holds `P(q)`,
    /// channel 2 the direction `p_k - q` and the last scalar `|p_k - q|`, for `p_k` read back from
    /// channel 0.
    #[test]
    fn surface_features_hold_the_nearest_point_offset_and_distance() {
        let (e, joints) = embedding(true);
        let mut x = vec![0f32; 9 + joints];
        x[..9].copy_from_slice(&[0.3, -0.2, 0.5, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        let q = [0.7f32, 0.1, -0.4];
        let tok = e
            .embed(&x, &[10], Some(&[q]), DType::F64, &Device::Cpu)
            .unwrap();
        let mv: Vec<f64> = tok.mv.flatten_all().unwrap().to_vec1().unwrap();
        let s: Vec<f64> = tok.s.flatten_all().unwrap().to_vec1().unwrap();
        let sc = e.scalar_channels();
        let qd = q.map(f64::from);
        for k in 1..e.tokens() {
            let chan = |c: usize| {
                let b = (k * GRASP_MV_CHANNELS + c) * 16;
                Multivector::from_slice(&mv[b..b + 16]).unwrap()
            };
            let p = embed::extract_point(&chan(0));
            let offset: [f64; 3] = core::array::from_fn(|a| p[a] - qd[a]);
            for (c, want) in [(1, embed::point(qd)), (2, embed::direction(offset))] {
                let got = chan(c);
                for j in 0..16 {
                    assert!((got[j] - want[j]).abs() < 1e-6, "token {k} channel {c}");
                }
            }
            let dist = offset.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!(
                (s[k * sc + sc - 1] - dist).abs() < 1e-5,
                "token {k} distance"
            );
        }
        // the root token has no surface distance
        assert_eq!(s[sc - 1], 0.0);
    }

    #[test]
    fn surface_features_need_keypoints_and_a_cloud() {
        assert!(GraspEmbedding::new(24, 8, 100, None, true).is_err());
        let (e, joints) = embedding(true);
        let x = vec![0.1f32; 9 + joints];
        for cloud in [None, Some(&[][..])] {
            let err = e
                .embed(&x, &[3], cloud, DType::F32, &Device::Cpu)
                .unwrap_err();
            assert!(err.to_string().contains("point cloud"), "{err}");
        }
        let (plain, _) = embedding(false);
        assert_eq!(plain.scalar_channels() + 1, e.scalar_channels());
        assert!(plain
            .embed(&x, &[3], None, DType::F32, &Device::Cpu)
            .is_ok());
    }
}
