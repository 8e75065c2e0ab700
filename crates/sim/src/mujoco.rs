//! The MuJoCo engine (cargo feature `mujoco`): one grasp's world ([`crate::mjcf`]) compiled by
//! MuJoCo 3.17 and stepped through mujoco-rs, behind the same [`Physics`] as the Rapier scene.
//!
//! One protocol step of `dt` is [`SUBSTEPS`] MuJoCo steps of `dt / SUBSTEPS`. Per protocol step:
//! - the object's velocity advances as [`ObjectStep`] says, by writing the free joint's velocity
//!   (its linear part is the body origin's, so a change common to it leaves the angular velocity
//!   alone and is the change of the centre of mass's velocity): `Explicit` (`isaac`, the settle)
//!   is PhysX's `v <- (v + F/m dt) max(0, 1 - c dt)`, `w <- w max(0, 1 - c_w dt)` before the
//!   substeps; `Leapfrog` (`strict`'s undamped load) adds `a dt / 2` before and after them. The
//!   load is thus the protocol's impulse at the centre of mass, and the damping the protocol's
//!   discretisation; MuJoCo's own joint damping would be `v / (1 + c dt)` per step (5.25 cm for
//!   the free object instead of the protocol's 3.82) with one coefficient for the linear and
//!   angular parts, which the protocol sets apart (10 and 100 1/s);
//! - before every substep each finger's torque is the protocol's drive taken implicitly, as a
//!   PhysX drive (a constraint of the solver) is: with `h = dt / SUBSTEPS`, the joint's diagonal
//!   entry `M` of the joint-space inertia (armature included) and `c = k h + d`, the torque that
//!   meets `tau = k (q* - q - h v') - d v'` for `v' = v + h tau / M` is
//!   `tau = (k (q* - q) - c v) / (1 + c h / M)`, then clipped to the joint's torque limit, and a
//!   `motor` applies it. MuJoCo's own `position` actuator integrates its `kv` term implicitly only
//!   while the force is inside its `forcerange`: clipped, 400 N m s/rad on a 0.01 kg m^2 joint is
//!   explicit and the torque flips between its limits every step (a 0.5 rad command on a 0.9 N m
//!   joint moves it 0.02 rad in a second). The joint is taken alone: a finger the object blocks
//!   pushes with `k e / (1 + c h / M)`, about 1.2 N m for `e` = 0.5 rad, where PhysX, solving the
//!   drive with the contacts, reaches the clip. Under `strict` (clip 0.7-2.4 N m) that is about
//!   the same squeeze; under `isaac` (clip 100 N m) MuJoCo squeezes far less than Rapier and the
//!   anchor. The explicit drive `clip(k e - d v)` with each finger's speed held to the implicit
//!   drive's (full clipped torque on a blocked finger) squeezes 2 kN at the fingertips under
//!   `isaac`, which MuJoCo's soft contacts cannot hold: 3 of GenDexGrasp's first 64 apple grasps
//!   hold (16 substeps: 54);
//! - after every substep the finger speeds are clamped to the drive's maximum (PhysX's joint
//!   speed limit).
//!
//! MuJoCo's warnings on a diverging state (bad `qacc`, `qpos`, `qvel`: it resets the data) make
//! the object's pose NaN, which the evaluator reports as a diverged simulation.

use std::sync::Arc;

use mujoco_rs::mujoco_c::{mjtState, mjtWarning};
use mujoco_rs::prelude::*;

use crate::error::{Result, SimError};
use crate::mjcf::{grasp_scene, Actuation, GraspWorld, SUBSTEPS};
use crate::physics::{ObjectStep, Physics};
use crate::protocol::{Drive, ProtocolParams};

/// The state a reset restores: MuJoCo's integration state (positions, velocities, controls,
/// applied forces, warm start, time).
const STATE: u32 = mjtState::mjSTATE_INTEGRATION as u32;

/// Number of `qpos` / `qvel` entries of the object's free joint (MuJoCo puts it first).
const FREE_QPOS: usize = 7;
const FREE_QVEL: usize = 6;

/// The object's centre of mass and orientation (unit quaternion `w, x, y, z`) in the scene frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectPose {
    pub centre: [f64; 3],
    pub rotation: [f64; 4],
}

/// A finger joint's drive.
#[derive(Debug, Clone, Copy)]
struct JointDrive {
    target: f64,
    limit: f64,
}

/// One grasp's MuJoCo world.
pub struct MjScene {
    data: MjData<Arc<MjModel>>,
    joints: Vec<JointDrive>,
    drive: Drive,
    dt: f64,
    mass: f64,
    /// The object's centre of mass in its body frame.
    com: [f64; 3],
    /// Scratch space for the dense joint-space inertia.
    inertia: Vec<f64>,
}

/// A saved [`MjScene`] state.
#[derive(Debug, Clone)]
pub struct MjSnapshot(Box<[f64]>);

impl MjScene {
    /// Compiles an MJCF scene made by [`grasp_scene`] with [`Actuation::Torque`]; `label` names
    /// it in errors.
    fn compile(xml: &str, label: &str) -> Result<Arc<MjModel>> {
        MjModel::from_xml_string(xml)
            .map(Arc::new)
            .map_err(|e| SimError::InvalidArgument(format!("MuJoCo cannot load {label}: {e}")))
    }

    /// The world of one grasp (see [`GraspWorld`]).
    pub fn with_hand(world: &GraspWorld) -> Result<MjScene> {
        let mjcf = grasp_scene(world, Actuation::Torque, world.object.name())?;
        let model = Self::compile(&mjcf.xml, world.object.name())?;
        let joints = mjcf
            .joints
            .iter()
            .map(|j| JointDrive {
                target: j.target,
                limit: j.limit,
            })
            .collect();
        Self::start(model, joints, world.params)
    }

    /// A world with only the object (no hand): the free-object calibration.
    pub fn object_only(params: &ProtocolParams, object: &crate::ObjectModel) -> Result<MjScene> {
        let mjcf = crate::mjcf::object_scene(params, object, object.name());
        let model = Self::compile(&mjcf, object.name())?;
        Self::start(model, Vec::new(), params)
    }

    fn start(
        model: Arc<MjModel>,
        joints: Vec<JointDrive>,
        params: &ProtocolParams,
    ) -> Result<Self> {
        let nv = model.ffi().nv as usize;
        if model.ffi().nq as usize != FREE_QPOS + joints.len() || nv != FREE_QVEL + joints.len() {
            return Err(SimError::InvalidArgument(format!(
                "the MuJoCo scene has {} positions and {nv} velocities for {} finger joints",
                model.ffi().nq,
                joints.len()
            )));
        }
        // body 0 is the world, body 1 the object
        let mass = model.body_mass()[1];
        let com = model.body_ipos()[1];
        let mut data = MjData::new(model);
        data.reset_keyframe(0)
            .map_err(|e| SimError::InvalidArgument(format!("MuJoCo keyframe: {e}")))?;
        data.forward();
        Ok(MjScene {
            data,
            joints,
            drive: params.drive,
            dt: params.dt,
            mass,
            com,
            inertia: vec![0.0; nv * nv],
        })
    }

    /// The finger joints' angles, in MuJoCo's joint order.
    pub fn joint_coordinates(&self) -> Vec<f64> {
        self.data.qpos()[FREE_QPOS..].to_vec()
    }

    /// Sets each finger's torque for the next substep of `h` s (see the module docs).
    fn drive(&mut self, h: f64) {
        let nv = self.inertia.len().isqrt();
        let filled = self.data.full_m(&mut self.inertia).is_ok();
        let Drive {
            stiffness: k,
            damping: d,
            ..
        } = self.drive;
        let c = k * h + d;
        let mut torque = vec![0.0; self.joints.len()];
        {
            let q = &self.data.qpos()[FREE_QPOS..];
            let v = &self.data.qvel()[FREE_QVEL..];
            for (j, drive) in self.joints.iter().enumerate() {
                let dof = FREE_QVEL + j;
                let m = if filled {
                    self.inertia[dof * nv + dof]
                } else {
                    self.drive.armature
                };
                let tau = (k * (drive.target - q[j]) - c * v[j]) / (1.0 + c * h / m);
                torque[j] = tau.clamp(-drive.limit, drive.limit);
            }
        }
        self.data.ctrl_mut().copy_from_slice(&torque);
    }

    /// Clamps the finger speeds to the drive's maximum.
    fn clamp_joint_speeds(&mut self) {
        let m = self.drive.max_velocity;
        for v in self.data.qvel_mut()[FREE_QVEL..].iter_mut() {
            *v = v.clamp(-m, m);
        }
    }

    /// Whether MuJoCo has flagged (and reset) a diverging state.
    fn diverged(&self) -> bool {
        let warnings = &self.data.ffi().warning;
        [
            mjtWarning::mjWARN_BADQACC,
            mjtWarning::mjWARN_BADQPOS,
            mjtWarning::mjWARN_BADQVEL,
        ]
        .iter()
        .any(|&w| warnings[w as usize].number > 0)
    }
}

impl Physics for MjScene {
    type Pose = ObjectPose;
    type Snapshot = MjSnapshot;

    fn step(&mut self, object_step: ObjectStep) {
        let dt = self.dt;
        let h = dt / SUBSTEPS as f64;
        let kick = |data: &mut MjData<Arc<MjModel>>, a: [f64; 3]| {
            for (v, a) in data.qvel_mut()[..3].iter_mut().zip(a) {
                *v += a * dt / 2.0;
            }
        };
        match object_step {
            ObjectStep::Explicit { force, damping } => {
                let (linear, angular) = ObjectStep::keep(damping, dt);
                let mass = self.mass;
                let qvel = self.data.qvel_mut();
                for (v, f) in qvel[..3].iter_mut().zip(force) {
                    *v = (*v + f / mass * dt) * linear;
                }
                for w in qvel[3..FREE_QVEL].iter_mut() {
                    *w *= angular;
                }
            }
            ObjectStep::Leapfrog { acceleration } => kick(&mut self.data, acceleration),
        }
        for _ in 0..SUBSTEPS {
            self.drive(h);
            self.data.step();
            self.clamp_joint_speeds();
        }
        if let ObjectStep::Leapfrog { acceleration } = object_step {
            kick(&mut self.data, acceleration);
        }
    }

    fn object_pose(&self) -> ObjectPose {
        if self.diverged() {
            return ObjectPose {
                centre: [f64::NAN; 3],
                rotation: [f64::NAN; 4],
            };
        }
        let q = self.data.qpos();
        let rotation = [q[3], q[4], q[5], q[6]];
        let c = rotate(rotation, self.com);
        ObjectPose {
            centre: [q[0] + c[0], q[1] + c[1], q[2] + c[2]],
            rotation,
        }
    }

    fn motion(start: &ObjectPose, end: &ObjectPose) -> (f64, f64) {
        let d: f64 = (0..3)
            .map(|k| (end.centre[k] - start.centre[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        // the angle of end * start^-1 is 2 acos |<start, end>| for unit quaternions
        let dot: f64 = (0..4).map(|k| start.rotation[k] * end.rotation[k]).sum();
        let norms: f64 = (0..4)
            .map(|k| start.rotation[k].powi(2))
            .sum::<f64>()
            .sqrt()
            * (0..4).map(|k| end.rotation[k].powi(2)).sum::<f64>().sqrt();
        let angle = 2.0 * (dot.abs() / norms).min(1.0).acos();
        (d, angle.to_degrees())
    }

    fn object_mass(&self) -> f64 {
        self.mass
    }

    fn stop_object(&mut self) {
        self.data.qvel_mut()[..FREE_QVEL].fill(0.0);
    }

    fn snapshot(&self) -> MjSnapshot {
        MjSnapshot(self.data.state(STATE))
    }

    fn restore(&mut self, snapshot: &MjSnapshot) {
        // a state read from this data always fits it
        if self.data.set_state(&snapshot.0, STATE).is_ok() {
            self.data.forward();
        }
    }
}

/// `v` turned by the unit quaternion `q` (`w, x, y, z`).
fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let u = [x, y, z];
    let t = geom::vec3::scale(geom::vec3::cross(u, v), 2.0);
    let ut = geom::vec3::cross(u, t);
    [
        v[0] + w * t[0] + ut[0],
        v[1] + w * t[1] + ut[1],
        v[2] + w * t[2] + ut[2],
    ]
}
