//! `Guidance`: the physics term of guided sampling, `grad L_phys` with respect to the 33-D grasp
//! `[t, r6, q]` in the object frame (metres, radians), batched. The model depends only on this
//! trait; [`PhysGuidance`] adapts `diffphys`'s [`PhysLoss`].

use crate::error::{ModelError, Result};
use diffphys::PhysLoss;

/// A batched gradient of a loss on grasps.
pub trait Guidance {
    /// `dL/dg` for each grasp `g` (object frame).
    fn grad(&self, grasps: &[[f32; 33]]) -> Result<Vec<[f32; 33]>>;
}

/// `L_phys` of `diffphys` (stability + range + joint-limit terms) as guidance.
pub struct PhysGuidance<'a> {
    loss: PhysLoss<'a>,
}

impl<'a> PhysGuidance<'a> {
    /// Guidance by `loss` (its hand must have 24 joints).
    pub fn new(loss: PhysLoss<'a>) -> Result<Self> {
        if loss.hand().grasp_dim() != 33 {
            return Err(ModelError::config(
                "guidance",
                format!(
                    "needs a 33-D grasp, the hand has {}",
                    loss.hand().grasp_dim()
                ),
            ));
        }
        Ok(Self { loss })
    }
}

impl Guidance for PhysGuidance<'_> {
    fn grad(&self, grasps: &[[f32; 33]]) -> Result<Vec<[f32; 33]>> {
        let flat: Vec<f64> = grasps.iter().flatten().map(|&v| f64::from(v)).collect();
        let evals = self
            .loss
            .loss_and_grad_flat(&flat)
            .map_err(|e| ModelError::Guidance(e.to_string()))?;
        evals
            .into_iter()
            .map(|e| {
                let e = e.map_err(|e| ModelError::Guidance(e.to_string()))?;
                let mut g = [0f32; 33];
                if e.grad.len() != 33 {
                    return Err(ModelError::shape(
                        "physics gradient",
                        "33 floats",
                        e.grad.len().to_string(),
                    ));
                }
                for (o, v) in g.iter_mut().zip(&e.grad) {
                    *o = *v as f32;
                }
                Ok(g)
            })
            .collect()
    }
}
