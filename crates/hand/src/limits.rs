//! Joint limits as vectors in coordinate order.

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
