//! Initialisation around the object (DexGraspNet §III-B, simplified): an approach direction `u`
//! uniform on the sphere; the palm centre at `c + u (s(u) + gap)` with `c` the object's bounding-box
//! centre, `s(u) = max_v (v - c)·u` its support along `u` and `gap ~ U[gap_min, gap_max]`; the palm
//! normal `-u` tilted by an angle `≤ max_tilt` about a random axis, the palm rolled uniformly about
//! it; joints `q = clamp(q_canonical + σ (q_hi - q_lo) ε)`, `ε ~ N(0, 1)`; each contact uniform
//! among the candidates its slot may take ([`ContactRule`]).

use geom::vec3::{add, cross, dot, normalize, scale, sub, Vec3};
use hand::pose::{axis_angle, mat_mul, mat_vec, transpose, Mat3};
use hand::{matrix_to_rot6d, Pose};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::error::{Result, SynthError};
use crate::synth_hand::{ContactRule, SynthHand};

/// Parameters of the initial distribution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InitConfig {
    /// Palm-surface gap range (m).
    pub gap_min: f64,
    pub gap_max: f64,
    /// Largest tilt of the palm normal away from the object centre (rad).
    pub max_tilt: f64,
    /// Joint jitter as a fraction of each joint's range (DexGraspNet's `jitter_strength` 0.1).
    pub joint_jitter: f64,
    /// Contact points per grasp (DexGraspNet: 4).
    pub contacts: usize,
    /// Where each contact may lie.
    pub contact_rule: ContactRule,
}

impl Default for InitConfig {
    fn default() -> Self {
        InitConfig {
            gap_min: 0.01,
            gap_max: 0.04,
            max_tilt: 15f64.to_radians(),
            joint_jitter: 0.1,
            contacts: 4,
            contact_rule: ContactRule::ThumbOpposed,
        }
    }
}

/// An initial grasp and its contact candidate indices.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialGrasp {
    pub grasp: Vec<f64>,
    pub contacts: Vec<usize>,
}

/// Samples initial grasps around one object.
#[derive(Debug, Clone)]
pub struct Initializer<'a> {
    pub hand: &'a SynthHand,
    /// Points of the object (vertices) for the support function.
    pub object_points: &'a [Vec3],
    pub center: Vec3,
    pub config: InitConfig,
}

/// A uniform random unit vector.
pub fn random_unit(rng: &mut impl Rng) -> Vec3 {
    loop {
        let v: Vec3 = [0; 3].map(|_| rng.sample::<f64, _>(StandardNormal));
        let n = dot(v, v).sqrt();
        if n > 1e-9 {
            return scale(v, 1.0 / n);
        }
    }
}

/// A unit vector orthogonal to `n`, uniformly distributed on that circle.
fn random_perpendicular(n: Vec3, rng: &mut impl Rng) -> Vec3 {
    loop {
        let v = random_unit(rng);
        let p = sub(v, scale(n, dot(v, n)));
        let len = dot(p, p).sqrt();
        if len > 1e-6 {
            return scale(p, 1.0 / len);
        }
    }
}

fn frame(n: Vec3, a: Vec3) -> Mat3 {
    let c = cross(n, a);
    [[n[0], a[0], c[0]], [n[1], a[1], c[1]], [n[2], a[2], c[2]]]
}

impl<'a> Initializer<'a> {
    /// An initialiser; the centre is the bounding-box centre of `object_points`.
    pub fn new(hand: &'a SynthHand, object_points: &'a [Vec3], config: InitConfig) -> Result<Self> {
        if object_points.is_empty() {
            return Err(SynthError::InvalidArgument("object has no points".into()));
        }
        if config.contacts == 0
            || config.gap_min.partial_cmp(&config.gap_max) == Some(std::cmp::Ordering::Greater)
            || config.gap_min.is_nan()
            || !config.gap_max.is_finite()
        {
            return Err(SynthError::InvalidArgument(format!(
                "init config {config:?}: need contacts >= 1 and finite gap_min <= gap_max"
            )));
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in object_points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        Ok(Initializer {
            hand,
            object_points,
            center: [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k])),
            config,
        })
    }

    /// One initial grasp.
    pub fn sample(&self, rng: &mut impl Rng) -> InitialGrasp {
        let c = &self.config;
        let u = random_unit(rng);
        let support = self
            .object_points
            .iter()
            .map(|p| dot(sub(*p, self.center), u))
            .fold(f64::NEG_INFINITY, f64::max);
        let gap = c.gap_min + (c.gap_max - c.gap_min) * rng.random::<f64>();
        let palm_world = add(self.center, scale(u, support + gap));
        let tilt_axis = random_perpendicular(u, rng);
        let tilt = c.max_tilt * rng.random::<f64>();
        let n_w = normalize(mat_vec(&axis_angle(tilt_axis, tilt), scale(u, -1.0)));
        let a_w = random_perpendicular(n_w, rng);
        let palm = &self.hand.palm;
        let r_palm = mat_mul(&frame(n_w, a_w), &transpose(&frame(palm.normal, palm.axis)));

        let model = &self.hand.model;
        let limits = model.limits();
        let mut q: Vec<f64> = self
            .hand
            .canonical
            .iter()
            .enumerate()
            .map(|(j, &q0)| {
                let e: f64 = rng.sample(StandardNormal);
                q0 + c.joint_jitter * (limits.upper[j] - limits.lower[j]) * e
            })
            .collect();
        limits.clamp(&mut q);
        let palm_in_root = model.tree().link_poses(&q)[palm.link];
        let palm_pose = Pose {
            rotation: r_palm,
            translation: sub(palm_world, mat_vec(&r_palm, palm.center)),
        };
        let root = palm_pose.compose(&palm_in_root.inverse());
        let mut grasp = root.translation.to_vec();
        grasp.extend(matrix_to_rot6d(&root.rotation));
        grasp.extend(q);
        let contacts = (0..c.contacts)
            .map(|slot| self.hand.draw_contact(c.contact_rule, slot, rng))
            .collect();
        InitialGrasp { grasp, contacts }
    }
}
