//! The differentiable physics refinement layer of GAGrasp (paper §4.3, after Fast-Grasp'D):
//! `L_phys = L_stability + a1 L_range + a2 L_limit` (`a1 = 0.01`, `a2 = 10`) and its gradient with
//! respect to the 33-D grasp, for guiding the denoiser and for standalone refinement.
//!
//! * [`ObjectField`]: the object's SDF as a cubic B-spline (C¹ normals: the grid analogue of
//!   Fast-Grasp'D's Phong normal smoothing), centre of mass and bounding radius.
//! * [`ContactModel`]: penalty contact (stiffness, Hunt–Crossley damping, smooth Coulomb friction) with
//!   Fast-Grasp'D's leaky gradient for points out of contact.
//! * [`StabilityLoss`]: the object simulated in the object frame against the static hand for `T_sim`
//!   semi-implicit Euler steps from `M = 6` initial velocities, with a hand-written adjoint.
//! * [`JointLimitLoss`], [`RangeLoss`]: the regularisers.
//! * [`PenetrationLoss`]: this project's squared-hinge penalty on hand points inside the object, off in
//!   the paper's loss ([`PhysConfig::default`], used for guidance) and on in [`PhysConfig::refinement`]
//!   (used by `gagrasp refine`).
//! * [`ContactPadding`]: the contact-padding schedule.
//! * [`PhysLoss`]: the batched, threaded `grasps → (L_phys, ∂L_phys/∂g)` API; [`refine`] and
//!   [`job::run_refine`] for `gagrasp refine`.
//!
//! Everything is f64: a batch of 64 grasps takes well under the 50 ms budget on 2 cores (see the
//! `phys_loss` benchmark), so no f32 path is needed.

mod contact;
mod error;
mod field;
pub mod job;
mod limits;
mod padding;
mod penetration;
mod phys;
mod refine;
mod stability;

pub use contact::{ContactAdjoint, ContactForce, ContactModel};
pub use error::{DiffPhysError, Result};
pub use field::{FieldOptions, FieldSample, ObjectField};
pub use limits::{JointLimitLoss, RangeLoss};
pub use padding::ContactPadding;
pub use penetration::{PenetrationLoss, DEPTH_UNIT};
pub use phys::{PhysConfig, PhysEval, PhysLoss};
pub use refine::{refine, RefineOptions, RefineOutcome};
pub use stability::{
    initial_velocities, ContactPoint, ContactPointGrad, StabilityEval, StabilityLoss,
};
