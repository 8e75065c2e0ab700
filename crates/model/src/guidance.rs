//! `Guidance`: the physics term of guided sampling, `grad L_phys` with respect to the grasps
//! `[t, r6, q]` in the object frame (metres, radians), batched. The model depends only on this
//! trait; [`PhysGuidance`] adapts `diffphys`'s [`PhysLoss`].

use crate::error::{ModelError, Result};
use diffphys::PhysLoss;
use hand::GraspSet;

/// A batched gradient of a loss on grasps.
pub trait Guidance {
    /// Joint coordinates of the hand whose grasps it takes.
    fn dof(&self) -> usize;
    /// `dL/dg` for each grasp `g` of `grasps` (object frame), in the same layout.
    fn grad(&self, grasps: &GraspSet) -> Result<GraspSet>;
}

/// `L_phys` of `diffphys` (stability + range + joint-limit terms) as guidance.
pub struct PhysGuidance<'a> {
    loss: PhysLoss<'a>,
}

impl<'a> PhysGuidance<'a> {
    /// Guidance by `loss`.
    pub fn new(loss: PhysLoss<'a>) -> Self {
        Self { loss }
    }
}

impl Guidance for PhysGuidance<'_> {
    fn dof(&self) -> usize {
        self.loss.hand().dof()
    }

    fn grad(&self, grasps: &GraspSet) -> Result<GraspSet> {
        let evals = self
            .loss
            .loss_and_grad_flat(grasps.as_flat())
            .map_err(|e| ModelError::Guidance(e.to_string()))?;
        let mut out = GraspSet::new(grasps.dof());
        for e in evals {
            let e = e.map_err(|e| ModelError::Guidance(e.to_string()))?;
            out.push(&e.grad)?;
        }
        Ok(out)
    }
}
