//! The hand as the synthesiser sees it: contact candidates, penetration points, self-penetration
//! keypoints, collision primitives, the palm frame and a canonical pre-grasp posture.
//!
//! * Contact candidates (DexGraspNet's `contact_candidates`) are the sampled surface points of the palm
//!   and of every proximal, middle and distal phalanx. GenDexGrasp's `contact_shadowhand.json` is not
//!   used: its vertex indices exceed the OBJ vertex counts (trimesh splits vertices per `(v, vn)` pair)
//!   and none of the orders trimesh could produce (first occurrence, sorted by `(v, vn)` or `(vn, v)`)
//!   gives groups whose vertices share a side of the link, so the mapping could not be verified.
//! * Self-penetration keypoints (DexGraspNet's `penetration_keypoints`) lie on each phalanx's axis, at
//!   a quarter and three quarters of the way from its joint to the next; pairs on different fingers
//!   closer than [`KEYPOINT_CLEARANCE`] are penalised.
//! * Pads: a candidate is a pad when, in the canonical posture, its outward normal points within
//!   [`PAD_CONE_DEG`] of the grasp centre, [`GRASP_CENTRE_REACH`] in front of the palm centre along the
//!   palm normal: the side of a link that the closure squeeze presses into an object held in the
//!   hand. [`ContactRule::ThumbOpposed`] puts the first contact on a pad of the thumb's middle or
//!   distal phalanx and the others on pads of the other phalanges or the palm, so that the contacts
//!   the force-closure term balances are the ones the fingers can press with.
//! * The palm normal is the direction the middle finger's middle phalanx moves in the palm frame when
//!   MFJ3 flexes, made orthogonal to the palm's long axis `z`; the palm centre is the mean of the palm
//!   surface points that face that way.

use std::collections::BTreeMap;

use geom::vec3::{add, dot, norm, normalize, scale, sub, Vec3};
use hand::{HandModel, LinkPoint, Pose, Shape};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Result, SynthError};

/// Two keypoints on different fingers closer than this (m) are in self-penetration (DexGraspNet: 0.02).
pub const KEYPOINT_CLEARANCE: f64 = 0.018;

/// Half-angle (degrees) of the cone about the direction to the grasp centre that a pad's normal lies in.
pub const PAD_CONE_DEG: f64 = 60.0;

/// Distance (m) of the grasp centre in front of the palm centre.
pub const GRASP_CENTRE_REACH: f64 = 0.04;

/// Which candidates each contact slot may take.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactRule {
    /// Every slot anywhere on the palm and the phalanges (DexGraspNet).
    Anywhere,
    /// Slot 0 on a pad of the thumb's middle or distal phalanx, the others on pads of the other
    /// phalanges or the palm's grasping side.
    ThumbOpposed,
}

/// A collision primitive of a link, placed in the link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Primitive {
    Box {
        half: Vec3,
    },
    Sphere {
        radius: f64,
    },
    /// Along z, `half_length` from the centre to either cap.
    Cylinder {
        radius: f64,
        half_length: f64,
    },
    Capsule {
        radius: f64,
        half_length: f64,
    },
}

impl Primitive {
    /// Penetration depth `max(-sd(p), 0)` of a point in the primitive's frame and its gradient; `None` outside.
    pub fn depth(&self, p: Vec3) -> Option<(f64, Vec3)> {
        match *self {
            Primitive::Box { half } => {
                let q = [0, 1, 2].map(|k| p[k].abs() - half[k]);
                if q.iter().any(|&v| v >= 0.0) {
                    return None;
                }
                let k = (0..3).fold(0, |b, k| if q[k] > q[b] { k } else { b });
                let mut g = [0.0; 3];
                g[k] = -p[k].signum();
                Some((-q[k], g))
            }
            Primitive::Sphere { radius } => {
                let r = norm(p);
                (r < radius && r > 0.0).then(|| (radius - r, scale(p, -1.0 / r)))
            }
            Primitive::Cylinder {
                radius,
                half_length,
            } => {
                let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
                let (a, b) = (rho - radius, p[2].abs() - half_length);
                if a >= 0.0 || b >= 0.0 {
                    return None;
                }
                if a > b && rho > 0.0 {
                    Some((-a, [-p[0] / rho, -p[1] / rho, 0.0]))
                } else {
                    Some((-b, [0.0, 0.0, -p[2].signum()]))
                }
            }
            Primitive::Capsule {
                radius,
                half_length,
            } => {
                let v = [p[0], p[1], p[2] - p[2].clamp(-half_length, half_length)];
                let r = norm(v);
                (r < radius && r > 0.0).then(|| (radius - r, scale(v, -1.0 / r)))
            }
        }
    }

    /// Radius of a sphere about the primitive's centre that contains it.
    pub fn bound(&self) -> f64 {
        match *self {
            Primitive::Box { half } => norm(half),
            Primitive::Sphere { radius } => radius,
            Primitive::Cylinder {
                radius,
                half_length,
            } => (radius * radius + half_length * half_length).sqrt(),
            Primitive::Capsule {
                radius,
                half_length,
            } => radius + half_length,
        }
    }
}

/// A primitive attached to a link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkPrimitive {
    pub link: usize,
    /// The primitive's frame in the link frame.
    pub origin: Pose,
    pub primitive: Primitive,
}

/// The palm's frame: link, inward (grasping-side) unit normal and centre, in the palm link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PalmFrame {
    pub link: usize,
    pub normal: Vec3,
    /// The palm's long axis (towards the fingers), orthogonal to `normal`.
    pub axis: Vec3,
    pub center: Vec3,
}

/// A hand model with everything the energy and the initialiser need.
#[derive(Debug, Clone)]
pub struct SynthHand {
    pub model: HandModel,
    pub candidates: Vec<LinkPoint>,
    /// Outward unit normal of each candidate, in its link frame.
    pub candidate_normals: Vec<Vec3>,
    pub penetration_points: Vec<LinkPoint>,
    pub keypoints: Vec<LinkPoint>,
    /// Finger of each keypoint (keypoints of one finger are never paired).
    pub keypoint_finger: Vec<usize>,
    pub primitives: Vec<LinkPrimitive>,
    pub palm: PalmFrame,
    /// The joint posture initialisation jitters around.
    pub canonical: Vec<f64>,
    /// The pads (candidates facing the grasp centre) of each link that has any, by link index.
    pub link_pads: Vec<Vec<usize>>,
    /// Every candidate index, the thumb's pads and the other pads (see [`ContactRule`]).
    anywhere: Vec<usize>,
    thumb_pads: Vec<usize>,
    opposing_pads: Vec<usize>,
}

fn is_phalanx(name: &str) -> bool {
    name.ends_with("proximal") || name.ends_with("middle") || name.ends_with("distal")
}

impl SynthHand {
    /// Derives the synthesiser's view of `model` (a ShadowHand-like hand with a `palm` link and `MFJ3`).
    pub fn new(model: HandModel) -> Result<Self> {
        let tree = model.tree();
        let names: Vec<&str> = tree.links().iter().map(|l| l.name.as_str()).collect();
        let surface = model.surface();
        let (candidates, candidate_normals): (Vec<LinkPoint>, Vec<Vec3>) = surface
            .points
            .iter()
            .zip(&surface.normals)
            .filter(|(p, _)| names[p.link] == "palm" || is_phalanx(names[p.link]))
            .map(|(p, n)| (*p, *n))
            .unzip();
        if candidates.is_empty() {
            return Err(SynthError::InvalidArgument(format!(
                "hand {} has no palm or phalanx surface points for contacts",
                model.name()
            )));
        }
        let mut keypoints = Vec::new();
        let mut keypoint_finger = Vec::new();
        let mut fingers: Vec<&str> = Vec::new();
        for (l, name) in names.iter().enumerate() {
            if !is_phalanx(name) {
                continue;
            }
            let Some(child) = tree.joints().iter().find(|j| j.parent == l) else {
                continue;
            };
            let end = child.origin.translation;
            let finger = &name[..2];
            let f = match fingers.iter().position(|x| x == &finger) {
                Some(f) => f,
                None => {
                    fingers.push(finger);
                    fingers.len() - 1
                }
            };
            for frac in [0.25, 0.75] {
                keypoints.push(LinkPoint {
                    link: l,
                    local: scale(end, frac),
                });
                keypoint_finger.push(f);
            }
        }
        let mut primitives = Vec::new();
        for l in 0..names.len() {
            for g in model.collision(l) {
                let primitive = match &g.shape {
                    Shape::Box { half_extents } => Primitive::Box {
                        half: *half_extents,
                    },
                    Shape::Sphere { radius } => Primitive::Sphere { radius: *radius },
                    Shape::Cylinder { radius, length } => Primitive::Cylinder {
                        radius: *radius,
                        half_length: length / 2.0,
                    },
                    Shape::Capsule { radius, length } => Primitive::Capsule {
                        radius: *radius,
                        half_length: length / 2.0,
                    },
                    Shape::Mesh { .. } => continue,
                };
                primitives.push(LinkPrimitive {
                    link: l,
                    origin: g.origin,
                    primitive,
                });
            }
        }
        let palm = palm_frame(&model)?;
        let canonical = canonical_posture(&model);
        let poses = tree.link_poses(&canonical);
        let centre =
            poses[palm.link].apply(add(palm.center, scale(palm.normal, GRASP_CENTRE_REACH)));
        let cone = PAD_CONE_DEG.to_radians().cos();
        let (mut thumb_pads, mut opposing_pads) = (Vec::new(), Vec::new());
        for (i, (lp, n)) in candidates.iter().zip(&candidate_normals).enumerate() {
            let x = poses[lp.link].apply(lp.local);
            let towards = normalize(sub(centre, x));
            if dot(poses[lp.link].rotate(*n), towards) < cone {
                continue;
            }
            let name = names[lp.link];
            if name == "thmiddle" || name == "thdistal" {
                thumb_pads.push(i);
            } else if !name.starts_with("th") {
                opposing_pads.push(i);
            }
        }
        if thumb_pads.is_empty() || opposing_pads.is_empty() {
            return Err(SynthError::InvalidArgument(format!(
                "hand {} has no thumb pads or no opposing pads facing its grasp centre",
                model.name()
            )));
        }
        let mut by_link: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        for &c in thumb_pads.iter().chain(&opposing_pads) {
            by_link.entry(candidates[c].link).or_default().push(c);
        }
        let link_pads = by_link.into_values().collect();
        Ok(SynthHand {
            link_pads,
            candidate_normals,
            anywhere: (0..candidates.len()).collect(),
            thumb_pads,
            opposing_pads,
            penetration_points: surface.points.clone(),
            model,
            candidates,
            keypoints,
            keypoint_finger,
            primitives,
            palm,
            canonical,
        })
    }

    /// The candidates contact slot `slot` may take under `rule`.
    pub fn pool(&self, rule: ContactRule, slot: usize) -> &[usize] {
        match (rule, slot) {
            (ContactRule::Anywhere, _) => &self.anywhere,
            (ContactRule::ThumbOpposed, 0) => &self.thumb_pads,
            (ContactRule::ThumbOpposed, _) => &self.opposing_pads,
        }
    }

    /// A candidate for slot `slot` under `rule`, uniform among those it may take.
    pub fn draw_contact(&self, rule: ContactRule, slot: usize, rng: &mut impl Rng) -> usize {
        let pool = self.pool(rule, slot);
        pool[rng.random_range(0..pool.len())]
    }
}

fn palm_frame(model: &HandModel) -> Result<PalmFrame> {
    let missing =
        |what: &str| SynthError::InvalidArgument(format!("hand {} has no {what}", model.name()));
    let palm = model
        .link_index("palm")
        .ok_or_else(|| missing("link `palm`"))?;
    let middle = model
        .link_index("mfmiddle")
        .ok_or_else(|| missing("link `mfmiddle`"))?;
    let j3 = model
        .joint_names()
        .iter()
        .position(|n| *n == "MFJ3")
        .ok_or_else(|| missing("joint `MFJ3`"))?;
    let limits = model.limits();
    let mut q0 = vec![0.0; model.dof()];
    limits.clamp(&mut q0);
    let mut q1 = q0.clone();
    q1[j3] = limits.lower[j3] + 0.8 * (limits.upper[j3] - limits.lower[j3]);
    let in_palm = |q: &[f64]| {
        let poses = model.tree().link_poses(q);
        poses[palm].inverse().apply(poses[middle].translation)
    };
    let axis = [0.0, 0.0, 1.0];
    let d = sub(in_palm(&q1), in_palm(&q0));
    let normal = normalize(sub(d, scale(axis, dot(d, axis))));
    let s = model.surface();
    let facing: Vec<Vec3> = s
        .points
        .iter()
        .zip(&s.normals)
        .filter(|(p, n)| p.link == palm && dot(**n, normal) > 0.7)
        .map(|(p, _)| p.local)
        .collect();
    if facing.is_empty() || !normal.iter().all(|v| v.is_finite()) {
        return Err(missing("palm surface facing the fingers' flexion"));
    }
    let center = scale(
        facing.iter().fold([0.0; 3], |a, p| add(a, *p)),
        1.0 / facing.len() as f64,
    );
    Ok(PalmFrame {
        link: palm,
        normal,
        axis,
        center,
    })
}

/// DexGraspNet-like pre-grasp: fingers' flexion joints at 15 % of their range, the little finger's
/// metacarpal at its lower limit, everything else (abduction, thumb, wrist) at mid-range.
fn canonical_posture(model: &HandModel) -> Vec<f64> {
    let limits = model.limits();
    model
        .joint_names()
        .iter()
        .enumerate()
        .map(|(j, name)| {
            let (lo, hi) = (limits.lower[j], limits.upper[j]);
            let flexion = !name.starts_with("TH")
                && (name.ends_with("J1") || name.ends_with("J2") || name.ends_with("J3"));
            if flexion {
                lo + 0.15 * (hi - lo)
            } else if name.ends_with("J5") && !name.starts_with("TH") {
                lo
            } else {
                0.5 * (lo + hi)
            }
        })
        .collect()
}
