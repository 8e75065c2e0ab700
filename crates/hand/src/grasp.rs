//! A grasp: the hand root's translation and 6D rotation in the object frame, and the joint angles.

use crate::error::{HandError, Result};

/// Length of the MultiDex ShadowHand grasp vector `[t (3), r6 (6), q (24)]`.
pub const MULTIDEX_GRASP_LEN: usize = 33;

/// A grasp of a hand with `joints.len()` coordinates. On disk and in flat batches it is the vector
/// `[translation (3), rot6d (6), joints (n)]` (MultiDex's layout; 33 floats for the ShadowHand).
/// `rot6d` holds the first two columns of the root-to-object rotation; `translation` is the root origin
/// in the object frame (metres); joints are radians (metres for prismatic joints) in depth-first URDF order.
#[derive(Debug, Clone, PartialEq)]
pub struct Grasp {
    pub translation: [f64; 3],
    pub rot6d: [f64; 6],
    pub joints: Vec<f64>,
}

impl Grasp {
    /// Splits a flat vector `[t, r6, q]` with `dof` joints.
    pub fn from_slice(v: &[f64], dof: usize) -> Result<Grasp> {
        if v.len() != 9 + dof {
            return Err(HandError::shape(
                "grasp vector",
                format!("{} floats ([t 3, r6 6, q {dof}])", 9 + dof),
                format!("{} floats", v.len()),
            ));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(HandError::NonFinite {
                source_name: "grasp vector".into(),
                location: format!("index {i}"),
            });
        }
        Ok(Grasp {
            translation: [v[0], v[1], v[2]],
            rot6d: [v[3], v[4], v[5], v[6], v[7], v[8]],
            joints: v[9..].to_vec(),
        })
    }

    /// The flat vector `[t, r6, q]`.
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(9 + self.joints.len());
        v.extend_from_slice(&self.translation);
        v.extend_from_slice(&self.rot6d);
        v.extend_from_slice(&self.joints);
        v
    }
}
