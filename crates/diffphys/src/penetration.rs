//! `L_pen`: how deep the hand sits inside the object, a squared hinge on the signed distance of the
//! hand's surface points (this project's addition to GAGrasp §4.3's `L_phys`).
//!
//! `L_pen = (1/N) Σ_i max(−d(p_i), 0)² / ℓ²` over the `N` surface points `p_i` of the hand, with `d`
//! the object field's signed distance (negative inside; the true surface, not the padded one) and
//! `ℓ = 1 mm`, so a hand with one point in `N` at 1 mm depth costs `1/N`. Its gradient is
//! `∂L_pen/∂p_i = −(2 / (N ℓ²)) max(−d_i, 0) ∇d(p_i)`, continuous (the hinge is squared), so central
//! finite differences check it like the rest of `L_phys`.
//!
//! Why: `L_stability` rewards contact forces, and the penalty contact's force grows with depth, so
//! descending `L_stability` alone pushes fingers further into the object (on 64 GenDexGrasp apple
//! grasps, 100 steps raised the evaluator's mean penetration from 18.05 to 19.58 mm). Contacts already
//! act within the padding `δ` outside the surface, so the hinge at `d = 0` leaves room to hold the
//! object without penetrating it.

/// `ℓ` (m): the depth unit of [`PenetrationLoss`].
pub const DEPTH_UNIT: f64 = 1.0e-3;

/// `L_pen` for a hand of `points` surface points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PenetrationLoss {
    /// `1 / (N ℓ²)`.
    norm: f64,
}

impl PenetrationLoss {
    /// The loss for a hand with `points` surface points (`N`, at least 1).
    pub fn new(points: usize) -> Self {
        PenetrationLoss {
            norm: 1.0 / (points.max(1) as f64 * DEPTH_UNIT * DEPTH_UNIT),
        }
    }

    /// One point's term `max(−d, 0)² / (N ℓ²)` and its derivative with respect to `d`.
    #[inline]
    pub fn term(&self, distance: f64) -> (f64, f64) {
        if distance >= 0.0 {
            (0.0, 0.0)
        } else {
            (self.norm * distance * distance, 2.0 * self.norm * distance)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn term_is_a_squared_hinge_with_its_derivative() {
        let l = PenetrationLoss::new(100);
        assert_eq!(l.term(0.0), (0.0, 0.0));
        assert_eq!(l.term(2e-3), (0.0, 0.0));
        // 2 mm deep on one point of 100: 4 / 100
        let (v, dv) = l.term(-2e-3);
        assert!((v - 0.04).abs() < 1e-12, "{v}");
        let h = 1e-9;
        let fd = (l.term(-2e-3 + h).0 - l.term(-2e-3 - h).0) / (2.0 * h);
        assert!((dv - fd).abs() <= 1e-6 * dv.abs(), "{dv} vs {fd}");
        assert!(dv < 0.0, "deeper must cost more");
    }
}
