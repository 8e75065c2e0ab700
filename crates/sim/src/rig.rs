//! The hand as rigid bodies: one body per actuated link (links behind fixed joints are folded into their
//! actuated ancestor), each carrying that link's URDF collision shapes.
//!
//! Shapes: boxes, capsules and spheres map to Rapier's primitives; cylinders (z-axis in URDF) to Rapier
//! cylinders turned from y to z; ellipsoids and meshes to the convex hull of their triangulation (the
//! ShadowHand's distal meshes are nearly convex).

use geom::vec3::Vec3;
use hand::{HandModel, JointKind, Pose, Shape};
use rapier3d::math::{Pose as RPose, Rotation, Vector};
use rapier3d::prelude::SharedShape;

use crate::convert::{pose, vector};
use crate::error::{Result, SimError};

/// Whether the joint called `name` is one of the wrist's (`WR*`): the squeeze leaves them at the grasp,
/// and the scene holds them there (see [`crate::scene`]).
pub fn is_wrist_joint(name: &str) -> bool {
    name.starts_with("WR")
}

/// How a rig joint moves its link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RigJointKind {
    Revolute,
    Prismatic,
}

/// The joint between a rig link and its parent rig link.
#[derive(Debug, Clone)]
pub struct RigJoint {
    pub kind: RigJointKind,
    /// Joint coordinate index in the grasp's joint vector.
    pub dof: usize,
    pub name: String,
    /// The child link frame in the parent rig link's frame at `q = 0`.
    pub origin: Pose,
    /// Unit axis in the child link frame.
    pub axis: Vec3,
    /// Coordinate limits (`±inf` for continuous joints).
    pub limits: (f64, f64),
}

/// One rigid body of the hand.
#[derive(Clone)]
pub struct RigLink {
    /// The hand link this body is (its frame is this link's frame).
    pub hand_link: usize,
    /// Parent rig link (`None` for the root).
    pub parent: Option<usize>,
    pub joint: Option<RigJoint>,
    /// Collision shapes in the body frame, with their poses.
    pub shapes: Vec<(RPose, SharedShape)>,
    /// The same shapes as the hand model gives them (primitives centred, cylinders and capsules
    /// along z), with their poses in the body frame: what an engine other than Rapier builds from.
    pub geometry: Vec<(Pose, Shape)>,
}

/// The hand's bodies in tree order (parents before children; body 0 is the root).
#[derive(Clone)]
pub struct HandRig {
    pub links: Vec<RigLink>,
}

impl HandRig {
    /// Builds the rig of `hand` from its kinematic tree and collision geometry.
    pub fn new(hand: &HandModel) -> Result<Self> {
        let tree = hand.tree();
        let n = tree.links().len();
        // rig body of each hand link, and the hand link's pose in that body's frame
        let mut body_of: Vec<Option<(usize, Pose)>> = vec![None; n];
        let mut links: Vec<RigLink> = Vec::new();
        let root = (0..n)
            .find(|&l| tree.links()[l].parent_joint.is_none())
            .ok_or_else(|| SimError::InvalidArgument("the hand's tree has no root link".into()))?;
        body_of[root] = Some((0, Pose::IDENTITY));
        links.push(RigLink {
            hand_link: root,
            parent: None,
            joint: None,
            shapes: Vec::new(),
            geometry: Vec::new(),
        });
        // joints are listed so that a joint's parent link is placed before its child (depth-first)
        for joint in tree.joints() {
            let (parent_body, parent_in_body) = body_of[joint.parent].ok_or_else(|| {
                SimError::InvalidArgument(format!(
                    "joint {} comes before its parent link",
                    joint.name
                ))
            })?;
            let origin = parent_in_body.compose(&joint.origin);
            let kind = match joint.kind {
                JointKind::Fixed => {
                    body_of[joint.child] = Some((parent_body, origin));
                    continue;
                }
                JointKind::Revolute | JointKind::Continuous => RigJointKind::Revolute,
                JointKind::Prismatic => RigJointKind::Prismatic,
            };
            let dof = joint.dof.ok_or_else(|| {
                SimError::InvalidArgument(format!(
                    "actuated joint {} has no coordinate",
                    joint.name
                ))
            })?;
            body_of[joint.child] = Some((links.len(), Pose::IDENTITY));
            links.push(RigLink {
                hand_link: joint.child,
                parent: Some(parent_body),
                joint: Some(RigJoint {
                    kind,
                    dof,
                    name: joint.name.clone(),
                    origin,
                    axis: joint.axis,
                    limits: joint.limits.unwrap_or((f64::NEG_INFINITY, f64::INFINITY)),
                }),
                shapes: Vec::new(),
                geometry: Vec::new(),
            });
        }
        for (l, placed) in body_of.iter().enumerate() {
            let Some((body, in_body)) = placed else {
                continue;
            };
            for g in hand.collision(l) {
                let (local, shape) = collision_shape(&g.shape)?;
                let placed = in_body.compose(&g.origin);
                let at = pose(&placed) * local;
                links[*body].shapes.push((at, shape));
                links[*body].geometry.push((placed, g.shape.clone()));
            }
        }
        Ok(HandRig { links })
    }

    /// The joint names in rig order (body 1..).
    pub fn joints(&self) -> impl Iterator<Item = &RigJoint> {
        self.links.iter().filter_map(|l| l.joint.as_ref())
    }
}

/// A Rapier shape for a link geometry, with a pose correcting for axis conventions.
fn collision_shape(shape: &Shape) -> Result<(RPose, SharedShape)> {
    let z_from_y = RPose::from_rotation(Rotation::from_rotation_arc(Vector::Y, Vector::Z));
    Ok(match shape {
        Shape::Box { half_extents } => {
            let h = vector(*half_extents);
            (RPose::IDENTITY, SharedShape::cuboid(h.x, h.y, h.z))
        }
        Shape::Cylinder { radius, length } => (
            z_from_y,
            SharedShape::cylinder((*length / 2.0) as f32, *radius as f32),
        ),
        Shape::Capsule { radius, length } => (
            RPose::IDENTITY,
            SharedShape::capsule_z((*length / 2.0) as f32, *radius as f32),
        ),
        Shape::Sphere { radius } => (RPose::IDENTITY, SharedShape::ball(*radius as f32)),
        Shape::Mesh { .. } => {
            let mesh = shape.to_mesh()?;
            let points: Vec<Vector> = mesh.vertices().iter().map(|&v| vector(v)).collect();
            let hull =
                SharedShape::convex_hull(&points).ok_or_else(|| SimError::Decomposition {
                    object: format!("hand link mesh {}", mesh.name()),
                    reason: "its vertices span no volume".into(),
                })?;
            (RPose::IDENTITY, hull)
        }
    })
}
