//! Hand models for GAGrasp: a URDF reader, the kinematic tree, forward kinematics batched over grasps
//! (f32 or f64 in, f64 arithmetic), link surface points, a hand-written Jacobian and vector-Jacobian
//! product with respect to the grasp `[t, r6, q]`, the built-in ShadowHand, the 6D rotation
//! representation, and MultiDex grasp files (torch `.pt`, JSON, NPZ).
//!
//! A grasp is `[t (3), r6 (6), q (n)]`: the root link's origin in the object frame (metres), the first
//! two columns of the root-to-object rotation, and the joint coordinates in depth-first URDF order.
//! A hand point maps as `x = R(r6) · T_link(q) · p + t`.

mod differentiable;
mod error;
mod geometry;
mod grasp;
mod grasp_set;
mod hand_model;
pub mod io;
mod kinematics;
mod limits;
pub mod pose;
mod real;
mod rotation;
mod shadowhand;
mod urdf;

pub use differentiable::PointsJacobian;
pub use error::{HandError, Result};
pub use geometry::{LinkGeometry, Shape};
pub use grasp::{Grasp, MULTIDEX_GRASP_LEN};
pub use grasp_set::GraspSet;
pub use hand_model::{
    HandModel, HandOptions, HandSurface, LinkPoint, MeshAxes, SurfaceBatch, DEFAULT_POINTS_PER_LINK,
};
pub use kinematics::{Joint, KinematicTree, Link};
pub use limits::{JointLimits, JOINT_LIMIT_TOLERANCE};
pub use pose::Pose;
pub use real::Real;
pub use rotation::{matrix_to_rot6d, rot6d_to_matrix, rot6d_with_jacobian, Rot6dDecoding};
pub use shadowhand::shadowhand_urdf;
pub use urdf::{Geometry, GeometryElement, JointKind, Urdf, UrdfJoint, UrdfLink};
