//! The physics grasp evaluator: Rapier, and MuJoCo with the `mujoco` feature ([`physics`]).

pub mod contact;
mod convert;
pub mod error;
pub mod evaluator;
pub mod frame;
pub mod grasp_input;
pub mod grid;
pub mod job;
pub mod metrics;
pub mod mjcf;
#[cfg(feature = "mujoco")]
pub mod mujoco;
pub mod object;
pub mod physics;
pub mod progress;
pub mod protocol;
pub mod report;
pub mod rig;
pub mod scene;
pub mod squeeze;
pub mod trial;

pub use error::{Result, SimError};
pub use evaluator::Evaluator;
pub use frame::SceneFrame;
pub use object::{ConvexDecomposition, DecompositionCache, ObjectModel};
pub use physics::Engine;
pub use progress::{Progress, Quiet};
pub use protocol::{Protocol, ProtocolParams};
pub use report::{EvalReport, GraspReport, ObjectSummary};
