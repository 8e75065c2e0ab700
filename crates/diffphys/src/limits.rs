//! The two regularisers of `L_phys` (GAGrasp §4.3): `L_limit` on the joint limits and `L_range`.

use geom::vec3::{norm, sub, Vec3};
use hand::JointLimits;

use crate::error::{DiffPhysError, Result};

/// `L_limit = Σ_j max(q_j − q_up,j, 0) + max(q_low,j − q_j, 0)`.
///
/// The paper prints the second term as `max(q − q_low, 0)`, which would penalise every joint above its
/// *lower* limit, i.e. nearly every valid pose; the intended hinge below the lower limit is
/// `max(q_low − q, 0)`, which is what this implements (zero exactly inside the limits). Joints with
/// infinite limits contribute nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimitLoss {
    limits: JointLimits,
}

impl JointLimitLoss {
    pub fn new(limits: JointLimits) -> Self {
        JointLimitLoss { limits }
    }

    /// The loss and `∂L/∂q` (subgradient 0 at the limits), added into `grad`.
    pub fn evaluate(&self, q: &[f64], grad: &mut [f64]) -> f64 {
        let mut loss = 0.0;
        for (j, &v) in q.iter().enumerate() {
            let (lo, hi) = (self.limits.lower[j], self.limits.upper[j]);
            if v > hi {
                loss += v - hi;
                grad[j] += 1.0;
            } else if v < lo {
                loss += lo - v;
                grad[j] -= 1.0;
            }
        }
        loss
    }
}

/// `L_range`: keeps the grasp in a sane range (GAGrasp §4.3's `L_range`, weight `a1 = 0.01`).
///
/// The paper does not spell the term out; it follows Fast-Grasp'D (Turpin et al. 2023), whose
/// matching term is
/// the mid-range joint L2. This implements that plus a band on the root position:
///
/// `L_range = Σ_j (q_j − m_j)² + max(‖t − c‖ − D_max, 0)² / ℓ² + max(D_min − ‖t − c‖, 0)² / ℓ²`
///
/// with `m_j` the midpoint of joint `j`'s range (joints with an infinite limit are skipped), `t` the hand
/// root (forearm origin), `c` the object's centre of mass, `D_max = ρ + reach` (`ρ` the object's bounding
/// radius) and `ℓ = 0.01` m, so a root 1 cm outside the band costs as much as one joint 1 rad off its
/// midpoint. The defaults `D_min = 0.15` m and `reach = 0.42` m bracket every one of the 1,664 GenDexGrasp
/// apple grasps (root distances 0.198–0.379 m) and the ShadowHand's forearm-to-fingertip length (0.44 m).
#[derive(Debug, Clone, PartialEq)]
pub struct RangeLoss {
    midpoint: Vec<f64>,
    bounded: Vec<bool>,
    /// `D_min` (m).
    pub min_distance: f64,
    /// `D_max − ρ` (m).
    pub reach: f64,
}

/// `ℓ` of [`RangeLoss`] (m).
const BAND_SCALE: f64 = 0.01;

impl RangeLoss {
    pub fn new(limits: &JointLimits, min_distance: f64, reach: f64) -> Result<Self> {
        if !(min_distance.is_finite() && reach.is_finite() && min_distance >= 0.0 && reach > 0.0) {
            return Err(DiffPhysError::config(
                "range",
                format!(
                    "min_distance {min_distance} and reach {reach} must be finite, >= 0 and > 0"
                ),
            ));
        }
        let bounded = limits
            .lower
            .iter()
            .zip(&limits.upper)
            .map(|(l, u)| l.is_finite() && u.is_finite())
            .collect();
        Ok(RangeLoss {
            midpoint: limits.midpoint(),
            bounded,
            min_distance,
            reach,
        })
    }

    /// The loss; its gradient is added into `grad_t` and `grad_q`.
    pub fn evaluate(
        &self,
        t: Vec3,
        q: &[f64],
        centre: Vec3,
        radius: f64,
        grad_t: &mut [f64],
        grad_q: &mut [f64],
    ) -> f64 {
        let mut loss = 0.0;
        for (j, &v) in q.iter().enumerate() {
            if self.bounded[j] {
                let e = v - self.midpoint[j];
                loss += e * e;
                grad_q[j] += 2.0 * e;
            }
        }
        let rel = sub(t, centre);
        let dist = norm(rel);
        let over = dist - (radius + self.reach);
        let under = self.min_distance - dist;
        let excess = if over > 0.0 {
            over
        } else if under > 0.0 {
            -under
        } else {
            0.0
        };
        if excess != 0.0 && dist > 0.0 {
            let s2 = BAND_SCALE * BAND_SCALE;
            loss += excess * excess / s2;
            for a in 0..3 {
                grad_t[a] += 2.0 * excess / s2 * rel[a] / dist;
            }
        }
        loss
    }
}
