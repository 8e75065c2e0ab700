//! Fast-Grasp'D's contact-padding schedule (Turpin et al. 2023): the contact offset `δ` starts
//! large, so that
//! points near but outside the surface already count as touching (coarse-to-fine, like Grasp'D's level
//! sets), and decays linearly to its final value.

use crate::error::{DiffPhysError, Result};

/// `δ(i) = end + (start − end) max(1 − i / iters, 0)` for iteration `i`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPadding {
    /// `δ` at iteration 0 (m).
    pub start: f64,
    /// `δ` from iteration `iters` on (m).
    pub end: f64,
    /// Length of the decay.
    pub iters: usize,
}

impl ContactPadding {
    /// A constant padding.
    pub fn constant(delta: f64) -> Self {
        ContactPadding {
            start: delta,
            end: delta,
            iters: 0,
        }
    }

    pub fn validate(&self) -> Result<()> {
        for (field, v) in [("padding.start", self.start), ("padding.end", self.end)] {
            if !(v.is_finite() && (0.0..=0.1).contains(&v)) {
                return Err(DiffPhysError::config(
                    field,
                    format!("{v} m must be in [0, 0.1]"),
                ));
            }
        }
        Ok(())
    }

    /// `δ(i)`.
    pub fn at(&self, i: usize) -> f64 {
        if i >= self.iters {
            self.end
        } else {
            let f = 1.0 - i as f64 / self.iters as f64;
            self.end + (self.start - self.end) * f
        }
    }
}
