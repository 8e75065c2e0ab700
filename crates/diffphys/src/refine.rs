//! Standalone refinement: gradient descent on `L_phys` with Fast-Grasp'D's per-group step scales and
//! contact-padding schedule (Turpin et al. 2023).
//!
//! Iteration `i`: `δ = padding.at(i)`, `g ← g − η S ∇L_phys(g; δ)` with `S` the per-group scale
//! (translation, 6D rotation, joints), each element's update clipped to `max_update` times its scale,
//! then the 6D rotation re-encoded from its decoded matrix (unit, orthogonal columns; same rotation).

use hand::{matrix_to_rot6d, rot6d_to_matrix, Grasp};
use rayon::prelude::*;

use crate::error::{DiffPhysError, Result};
use crate::padding::ContactPadding;
use crate::phys::{PhysEval, PhysLoss};

/// How [`refine`] descends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineOptions {
    /// Gradient steps `K`.
    pub iters: usize,
    /// `η`.
    pub step: f64,
    /// Padding schedule over the iterations.
    pub padding: ContactPadding,
    /// Scale of the translation step.
    pub translation_scale: f64,
    /// Scale of the 6D rotation step.
    pub rotation_scale: f64,
    /// Scale of the joint step.
    pub joint_scale: f64,
    /// Largest update of one element per iteration, before its group scale.
    pub max_update: f64,
}

impl Default for RefineOptions {
    /// 100 steps of `η = 1e-3` with scales translation 0.1, rotation 0.5, joints 1 (so joints move at
    /// most 0.02 rad and the root 2 mm per step); padding 5 mm → 2 mm over the first 60 steps.
    fn default() -> Self {
        RefineOptions {
            iters: 100,
            step: 1.0e-3,
            padding: ContactPadding {
                start: 5.0e-3,
                end: 2.0e-3,
                iters: 60,
            },
            translation_scale: 0.1,
            rotation_scale: 0.5,
            joint_scale: 1.0,
            max_update: 0.02,
        }
    }
}

impl RefineOptions {
    pub fn validate(&self) -> Result<()> {
        self.padding.validate()?;
        if self.iters > 1_000_000 {
            return Err(DiffPhysError::config(
                "refine.iters",
                format!("{} is more than 1000000", self.iters),
            ));
        }
        for (field, v) in [
            ("refine.step", self.step),
            ("refine.translation_scale", self.translation_scale),
            ("refine.rotation_scale", self.rotation_scale),
            ("refine.joint_scale", self.joint_scale),
            ("refine.max_update", self.max_update),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(DiffPhysError::config(
                    field,
                    format!("{v} must be finite and >= 0"),
                ));
            }
        }
        Ok(())
    }
}

/// One refined grasp with `L_phys` before and after (both at the final padding).
#[derive(Debug, Clone, PartialEq)]
pub struct RefineOutcome {
    pub grasp: Grasp,
    pub before: PhysEval,
    pub after: PhysEval,
}

/// Refines every grasp (in parallel over grasps; each grasp's descent is sequential, so the result does
/// not depend on the thread count). A grasp that cannot be evaluated gets its own error.
pub fn refine(
    loss: &PhysLoss<'_>,
    grasps: &[Grasp],
    options: &RefineOptions,
) -> Result<Vec<Result<RefineOutcome>>> {
    options.validate()?;
    let mut final_loss = loss.clone();
    final_loss.set_padding(options.padding.end)?;
    Ok(grasps
        .par_iter()
        .enumerate()
        .map(|(i, g)| refine_one(loss, &final_loss, i, g, options))
        .collect())
}

fn refine_one(
    loss: &PhysLoss<'_>,
    final_loss: &PhysLoss<'_>,
    index: usize,
    grasp: &Grasp,
    o: &RefineOptions,
) -> Result<RefineOutcome> {
    let mut g = grasp.to_vec();
    let before = final_loss.evaluate_one(index, &g, false)?;
    let mut local = loss.clone();
    let decoding = loss.hand().decoding();
    for it in 0..o.iters {
        local.set_padding(o.padding.at(it))?;
        let e = local.evaluate_one(index, &g, true)?;
        for (k, (v, d)) in g.iter_mut().zip(&e.grad).enumerate() {
            let s = match k {
                0..=2 => o.translation_scale,
                3..=8 => o.rotation_scale,
                _ => o.joint_scale,
            };
            *v -= s * (o.step * d).clamp(-o.max_update, o.max_update);
        }
        let r6 = [g[3], g[4], g[5], g[6], g[7], g[8]];
        g[3..9].copy_from_slice(&matrix_to_rot6d(&rot6d_to_matrix(&r6, decoding)));
    }
    let after = final_loss.evaluate_one(index, &g, false)?;
    let dof = loss.hand().dof();
    Ok(RefineOutcome {
        grasp: Grasp::from_slice(&g, dof)?,
        before,
        after,
    })
}
