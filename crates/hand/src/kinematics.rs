//! The kinematic tree of a URDF: links in depth-first order, joints with their coordinates, and
//! forward kinematics in the root frame.

use std::collections::HashMap;

use geom::vec3::{scale, Vec3};

use crate::error::{HandError, Result};
use crate::pose::{axis_angle, Pose};
use crate::urdf::{JointKind, Urdf};

/// A link of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub name: String,
    /// Index (into [`KinematicTree::joints`]) of the joint whose child this link is; `None` for the root.
    pub parent_joint: Option<usize>,
}

/// A joint of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Parent and child link indices (into [`KinematicTree::links`]).
    pub parent: usize,
    pub child: usize,
    /// Joint frame in the parent link frame.
    pub origin: Pose,
    /// Unit axis in the joint frame.
    pub axis: Vec3,
    /// `(lower, upper)` for revolute and prismatic joints.
    pub limits: Option<(f64, f64)>,
    /// Position of this joint's coordinate in the joint vector; `None` for fixed joints.
    pub dof: Option<usize>,
}

/// Links and joints in depth-first order from the root, children in file order (pytorch_kinematics'
/// order, which MultiDex's joint vectors use). Joint `j`'s child is link `j + 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct KinematicTree {
    links: Vec<Link>,
    joints: Vec<Joint>,
    dof_joints: Vec<usize>,
}

impl KinematicTree {
    /// Builds the tree, refusing dangling link references, duplicate names, links with two parents,
    /// several roots and cycles.
    pub fn from_urdf(urdf: &Urdf) -> Result<Self> {
        let err = |m: String| HandError::urdf(&urdf.source, m);
        let mut index = HashMap::new();
        for (i, l) in urdf.links.iter().enumerate() {
            if index.insert(l.name.as_str(), i).is_some() {
                return Err(err(format!("duplicate link name {:?}", l.name)));
            }
        }
        let mut parent_of: Vec<Option<usize>> = vec![None; urdf.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); urdf.links.len()];
        let mut names = HashMap::new();
        for (j, joint) in urdf.joints.iter().enumerate() {
            if names.insert(joint.name.as_str(), j).is_some() {
                return Err(err(format!("duplicate joint name {:?}", joint.name)));
            }
            let find = |n: &str| {
                index.get(n).copied().ok_or_else(|| {
                    err(format!(
                        "joint {:?} refers to the unknown link {n:?}",
                        joint.name
                    ))
                })
            };
            let (p, c) = (find(&joint.parent)?, find(&joint.child)?);
            if let Some(other) = parent_of[c] {
                return Err(err(format!(
                    "link {:?} is the child of two joints, {:?} and {:?}",
                    joint.child, urdf.joints[other].name, joint.name
                )));
            }
            parent_of[c] = Some(j);
            children[p].push(j);
        }
        let roots: Vec<usize> = (0..urdf.links.len())
            .filter(|&i| parent_of[i].is_none())
            .collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => {
                return Err(err(
                    "every link has a parent: the joints form a cycle".into()
                ))
            }
            many => {
                return Err(err(format!(
                    "several root links (not connected by joints): {:?}",
                    many.iter()
                        .map(|&i| urdf.links[i].name.as_str())
                        .collect::<Vec<_>>()
                )))
            }
        };
        let mut tree = KinematicTree {
            links: vec![Link {
                name: urdf.links[root].name.clone(),
                parent_joint: None,
            }],
            joints: Vec::new(),
            dof_joints: Vec::new(),
        };
        // pre-order depth-first walk, children in file order: a stack of (file joint index, parent tree link)
        let mut stack: Vec<(usize, usize)> = children[root].iter().rev().map(|&j| (j, 0)).collect();
        while let Some((j, parent)) = stack.pop() {
            let uj = &urdf.joints[j];
            let child_file = index[uj.child.as_str()];
            let child = tree.links.len();
            let dof = uj.kind.is_actuated().then(|| {
                tree.dof_joints.push(tree.joints.len());
                tree.dof_joints.len() - 1
            });
            tree.joints.push(Joint {
                name: uj.name.clone(),
                kind: uj.kind,
                parent,
                child,
                origin: uj.origin,
                axis: uj.axis,
                limits: uj.limits,
                dof,
            });
            tree.links.push(Link {
                name: uj.child.clone(),
                parent_joint: Some(tree.joints.len() - 1),
            });
            stack.extend(children[child_file].iter().rev().map(|&cj| (cj, child)));
        }
        if tree.links.len() != urdf.links.len() {
            let reached: Vec<&str> = tree.links.iter().map(|l| l.name.as_str()).collect();
            let missing: Vec<&str> = urdf
                .links
                .iter()
                .map(|l| l.name.as_str())
                .filter(|n| !reached.contains(n))
                .collect();
            return Err(err(format!(
                "links {missing:?} are not reachable from the root {:?}: their joints form a cycle",
                urdf.links[root].name
            )));
        }
        Ok(tree)
    }

    /// Links, root first, depth-first.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// Joints in depth-first order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Number of joint coordinates.
    pub fn dof(&self) -> usize {
        self.dof_joints.len()
    }

    /// The joint that owns coordinate `i`.
    pub fn dof_joint(&self, i: usize) -> &Joint {
        &self.joints[self.dof_joints[i]]
    }

    /// Names of the actuated joints in coordinate order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.dof_joints
            .iter()
            .map(|&j| self.joints[j].name.as_str())
            .collect()
    }

    /// Index of the link called `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// The joint's motion `motion(axis, q)`: a rotation by `q` about the axis (revolute, continuous),
    /// a translation by `q · axis` (prismatic), or the identity (fixed).
    pub fn joint_motion(joint: &Joint, q: f64) -> Pose {
        match joint.kind {
            JointKind::Revolute | JointKind::Continuous => Pose {
                rotation: axis_angle(joint.axis, q),
                translation: [0.0; 3],
            },
            JointKind::Prismatic => Pose {
                rotation: crate::pose::IDENTITY,
                translation: scale(joint.axis, q),
            },
            JointKind::Fixed => Pose::IDENTITY,
        }
    }

    /// Every link's pose in the root frame, `T_child = T_parent · origin · motion(axis, q)`.
    /// `q` must have [`KinematicTree::dof`] entries (checked by the callers in `HandModel`).
    pub fn link_poses(&self, q: &[f64]) -> Vec<Pose> {
        let mut poses = Vec::with_capacity(self.links.len());
        poses.push(Pose::IDENTITY);
        for joint in &self.joints {
            let qj = joint.dof.map_or(0.0, |d| q[d]);
            let frame = poses[joint.parent].compose(&joint.origin);
            poses.push(frame.compose(&Self::joint_motion(joint, qj)));
        }
        poses
    }
}
