//! Joint limits as vectors in coordinate order.

/// How far (rad, or m for prismatic joints) a joint of an input grasp may lie outside its limits
/// before the grasp is refused (the evaluator and refinement clamp a joint within it into its
/// limits, as the anchor's simulator does silently). GenDexGrasp's unfiltered apple grasps lie up
/// to 0.68 rad outside (median 0.23).
pub const JOINT_LIMIT_TOLERANCE: f64 = 0.75;

/// Lower and upper bounds per joint coordinate (`±inf` for continuous joints).
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl JointLimits {
    /// Clamps `q` into the limits in place.
    pub fn clamp(&self, q: &mut [f64]) {
        for ((v, lo), hi) in q.iter_mut().zip(&self.lower).zip(&self.upper) {
            *v = v.clamp(*lo, *hi);
        }
    }

    /// `Σ_i max(0, lo_i - q_i) + max(0, q_i - hi_i)`: zero exactly when `q` is within the limits.
    pub fn violation(&self, q: &[f64]) -> f64 {
        q.iter()
            .zip(&self.lower)
            .zip(&self.upper)
            .map(|((v, lo), hi)| (lo - v).max(0.0) + (v - hi).max(0.0))
            .sum()
    }

    /// The first joint of `q` outside its limits by more than [`JOINT_LIMIT_TOLERANCE`]: its index,
    /// value and range; `None` when every joint is within.
    pub fn beyond_tolerance(&self, q: &[f64]) -> Option<(usize, f64, f64, f64)> {
        q.iter()
            .zip(&self.lower)
            .zip(&self.upper)
            .enumerate()
            .find(|(_, ((v, lo), hi))| {
                **v < **lo - JOINT_LIMIT_TOLERANCE || **v > **hi + JOINT_LIMIT_TOLERANCE
            })
            .map(|(j, ((v, lo), hi))| (j, *v, *lo, *hi))
    }

    /// The midpoint of each range (0 for unbounded joints).
    pub fn midpoint(&self) -> Vec<f64> {
        self.lower
            .iter()
            .zip(&self.upper)
            .map(|(lo, hi)| {
                if lo.is_finite() && hi.is_finite() {
                    0.5 * (lo + hi)
                } else {
                    0.0
                }
            })
            .collect()
    }
}
