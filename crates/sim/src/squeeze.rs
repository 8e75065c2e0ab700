//! The anchor's closure squeeze (GenDexGrasp `_set_normal_force_pose`): the drive target is the grasp
//! after one Adam step on the finger joints (the wrist and the root stay) of the loss
//! `L(q) = mean over the 3N coordinates of |p_i(q) - (p_i(q0) + delta n_i)|^2`, where `p_i` are the N
//! hand surface points within `contact_distance` of the object and `n_i` their outward normals.
//!
//! At `q0`, `dL/dq_j = -(2 delta / 3N) sum_i n_i . dp_i/dq_j`, with `dp/dq_j = a_j x (p - o_j)` for a
//! revolute joint of world axis `a_j` through `o_j` (and `a_j` for a prismatic one). Adam's first step
//! is `-lr g / (|g| + eps)` (bias corrections cancel), so each joint that moves a masked point moves by
//! about `lr` in the direction that pushes the points into the object; the others stay.
//!
//! Not reproduced: the anchor stores its normals with `w = 1`, so they pick up the link translation
//! before the global rotation; this port uses the true normals.

use geom::vec3::{cross, dot};
use hand::{HandModel, JointKind};

use crate::contact::SurfaceContact;
use crate::frame::SceneGrasp;
use crate::protocol::Squeeze;

/// Adam's epsilon.
const ADAM_EPS: f64 = 1e-8;

/// Whether joint coordinate `dof` is a finger joint (everything but the wrist, `WR*`).
pub fn is_finger_joint(hand: &HandModel, dof: usize) -> bool {
    !crate::rig::is_wrist_joint(&hand.tree().dof_joint(dof).name)
}

/// The squeeze's drive targets for every joint coordinate of `grasp`, whose surface is `contact`.
pub fn squeeze_targets(
    squeeze: &Squeeze,
    hand: &HandModel,
    grasp: &SceneGrasp,
    contact: &SurfaceContact,
) -> hand::Result<Vec<f64>> {
    let poses = hand.link_poses(grasp.as_slice())?;
    let tree = hand.tree();
    let dof = hand.dof();
    let mut s = vec![0.0; dof];
    let mut masked = 0usize;
    for k in 0..contact.points.len() {
        if contact.distances[k] >= squeeze.contact_distance {
            continue;
        }
        masked += 1;
        let (p, n) = (contact.points[k], contact.normals[k]);
        for &j in hand.link_dofs(contact.links[k]) {
            if !is_finger_joint(hand, j) {
                continue;
            }
            let joint = tree.dof_joint(j);
            let frame = &poses[joint.child];
            let axis = frame.rotate(joint.axis);
            let dp = match joint.kind {
                JointKind::Prismatic => axis,
                _ => cross(axis, geom::vec3::sub(p, frame.translation)),
            };
            s[j] += dot(n, dp);
        }
    }
    let mut q: Vec<f64> = grasp.joints().to_vec();
    if masked == 0 {
        return Ok(q);
    }
    let scale = 2.0 * squeeze.push_distance / (3.0 * masked as f64);
    for (qj, sj) in q.iter_mut().zip(&s) {
        let g = -scale * sj;
        *qj -= squeeze.learning_rate * g / (g.abs() + ADAM_EPS);
    }
    Ok(q)
}
