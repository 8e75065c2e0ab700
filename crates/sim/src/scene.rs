//! One grasp's Rapier world, in the object's scene frame ([`crate::frame`]): the object as a free
//! dynamic body, the hand with its root fixed at the grasp's root pose and its finger joints
//! position-driven. Loads act at the object's centre of mass, and the object's motion is that of
//! its centre of mass and its orientation, so that nothing depends on where the mesh's own origin
//! lies.
//!
//! Wrist: held rigid at the grasp's angles, so that forearm, wrist and palm are one fixed body and each
//! finger is its own multibody (five of at most 5 joints instead of one of 24). The anchor drives the
//! wrist (stiffness 400, effort 5 N m) towards the grasp's own angles, since the squeeze leaves the wrist
//! alone; the only net wrench on the hand is the object's reaction to the load, at most
//! `0.5 m/s^2 x 2.4 kg` (`isaac`) or `9.81 m/s^2 x 0.24 kg` (`strict`, apple) on a ~0.1 m arm, 0.1-0.3 N m,
//! which turns a 400 N m/rad wrist by under 1 mrad (0.1 mm at the fingertips). Rapier's multibody
//! cost grows with the square of its degrees of freedom per link (a dense joint-space mass matrix,
//! rebuilt every substep), so the split is what makes the evaluator fast.
//!
//! Contacts: Rapier's defaults apart from the prediction distance, contact recycling included (a pair
//! keeps its contact points, riding on both bodies, until their relative pose drifts 5 cm or turns
//! 11 degrees). The generated grasps start with fingers up to 17-19 mm inside the object, and the
//! outcome depends on how such deep contacts are regenerated: with fresh contacts every step the
//! first 64 apple grasps pass 31/64 under `isaac` instead of 63/64 (with a 1 mm recycle window
//! strict objects are thrown metres). This is the least settled part of the port.
//!
//! Drive: each joint has a force-based position motor `tau = k (q* - q) - d q'` clipped to the joint's
//! torque limit (Rapier clips the motor's whole impulse, stiffness and damping terms together), the
//! joint limits, an armature added to the joint-space mass matrix, and a speed clamp applied to the
//! generalised velocities after every step (PhysX's max joint velocity). Hand links collide only with
//! the object, not with each other.
//!
//! Object velocity updates (see [`ObjectStep`]) are done here rather than by Rapier, so that the
//! damping discretisation is the anchor engine's and is stated: PhysX adds the step's velocity
//! change, multiplies by `max(0, 1 - c dt)`, then solves contacts and drifts. Rapier's own damping
//! (`v / (1 + c dt)` after the drift) would move a free object 5.25 cm in 60 steps instead of 3.82 cm.

use hand::HandModel;
use rapier3d::dynamics::{
    CCDSolver, CoefficientCombineRule, GenericJointBuilder, ImpulseJointSet, IntegrationParameters,
    IslandManager, JointAxesMask, JointAxis, MotorModel, MultibodyIndex, MultibodyJointSet,
    RigidBodyBuilder, RigidBodyHandle, RigidBodySet, SoftBodySet,
};
use rapier3d::geometry::{
    BroadPhaseBvh, ColliderBuilder, ColliderSet, Group, InteractionGroups, InteractionTestMode,
    NarrowPhase,
};
use rapier3d::math::{Pose as RPose, Rotation, Vector};
use rapier3d::pipeline::PhysicsPipeline;

use crate::convert::{pose, vector};
use crate::error::{Result, SimError};
use crate::frame::SceneGrasp;
use crate::object::ObjectModel;
pub use crate::physics::ObjectStep;
use crate::physics::Physics;
use crate::protocol::ProtocolParams;
use crate::rig::{is_wrist_joint, HandRig, RigJointKind};

/// Density given to the hand's collision shapes (kg/m^3): with the ShadowHand's boxes it gives link
/// masses of the URDF's order (proximal 13 g, palm 0.35 kg). Gravity is off, so only inertia matters.
pub const HAND_DENSITY: f32 = 5000.0;
/// Rapier's speculative-contact distance (m): the default 2 cm lets friction act across gaps
/// the hand never closes; 0.5 mm does not.
pub const PREDICTION_DISTANCE: f32 = 5e-4;
/// Rapier substeps per step (`num_solver_iterations`: each is a full substep of its TGS-soft solver,
/// multibody dynamics included). The anchor's PhysX runs TGS with 4 position iterations, but 4 Rapier
/// substeps leave this test unresolved: the squeeze drives 13-50 g finger links 0.5 rad into a 2.4 kg
/// object with 100 N m motors, a mass ratio of 50-200 that a substepping solver handles only with short
/// substeps. On the first 64 GenDexGrasp apple grasps `isaac` passes 58, 63 and 64 at 4, 8 and 16
/// substeps (median worst displacement 2.9, 1.5, 0.7 mm) and `strict` 54 and 57 at 4 and 8: 8 is the
/// fewest at which the outcome has settled, and it gives the independent port's 63/64 and 57/64.
/// Velocity iterations do not replace substeps (first 64, `isaac`/`strict`): 4 substeps x 2 PGS
/// iterations 60/55, 4 x 3 59/51, 3 x 3 58/46, 2 x 4 55/34, 6 x 1 58/55; no stabilisation iteration
/// at 8 substeps 33/4. This is what bounds the evaluator's speed: a step is ~75% Rapier multibody work
/// (the per-substep mass matrix, its factorisation, the generic joint and contact constraints), so
/// its cost is set by the substeps times the finger links.
pub const SOLVER_ITERATIONS: usize = 8;

const HAND_GROUP: Group = Group::GROUP_1;
const OBJECT_GROUP: Group = Group::GROUP_2;

/// The simulation state that a reset restores (everything but the pipeline's scratch space).
#[derive(Clone)]
struct State {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
}

/// A saved scene state (see [`Scene::snapshot`]).
#[derive(Clone)]
pub struct Snapshot(State);

/// One grasp's world.
pub struct Scene {
    state: State,
    pipeline: PhysicsPipeline,
    integration: IntegrationParameters,
    object: RigidBodyHandle,
    /// The hand's bodies in rig order.
    hand_bodies: Vec<RigidBodyHandle>,
    /// One multibody per finger.
    fingers: Vec<MultibodyIndex>,
    /// The joint coordinate of each rig link (body 1..) that does not move (the wrist).
    held: Vec<Option<f64>>,
    max_joint_velocity: f32,
}

impl Scene {
    /// A world with only the object (no hand): the free-object calibration.
    pub fn object_only(params: &ProtocolParams, object: &ObjectModel) -> Scene {
        let mut state = State {
            bodies: RigidBodySet::new(),
            colliders: ColliderSet::new(),
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::default(),
            narrow_phase: NarrowPhase::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
        };
        let handle = state.bodies.insert(
            RigidBodyBuilder::dynamic()
                .can_sleep(false)
                .gravity_scale(0.0),
        );
        state.colliders.insert_with_parent(
            ColliderBuilder::new(object.shape().clone())
                .density(params.object_density as f32)
                .friction(params.friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Average)
                .restitution(0.0)
                .collision_groups(InteractionGroups::new(
                    OBJECT_GROUP,
                    HAND_GROUP,
                    InteractionTestMode::And,
                )),
            handle,
            &mut state.bodies,
        );
        let integration = IntegrationParameters {
            dt: params.dt as f32,
            normalized_prediction_distance: PREDICTION_DISTANCE,
            num_solver_iterations: SOLVER_ITERATIONS,
            ..IntegrationParameters::default()
        };
        Scene {
            state,
            pipeline: PhysicsPipeline::new(),
            integration,
            object: handle,
            hand_bodies: Vec::new(),
            fingers: Vec::new(),
            held: Vec::new(),
            max_joint_velocity: params.drive.max_velocity as f32,
        }
    }

    /// The object plus the hand at `grasp` (joints already within their limits), each joint driven
    /// towards `targets`.
    pub fn with_hand(
        params: &ProtocolParams,
        object: &ObjectModel,
        hand: &HandModel,
        rig: &HandRig,
        grasp: &SceneGrasp,
        targets: &[f64],
    ) -> Result<Scene> {
        let mut scene = Scene::object_only(params, object);
        let link_poses = hand.link_poses(grasp.as_slice())?;
        let q = grasp.joints();
        let s = &mut scene.state;
        let moves = |link: &crate::rig::RigLink| {
            link.joint
                .as_ref()
                .is_some_and(|j| !is_wrist_joint(&j.name))
        };
        let mut handles = Vec::with_capacity(rig.links.len());
        for link in &rig.links {
            let at = pose(&link_poses[link.hand_link]);
            let builder = if moves(link) {
                RigidBodyBuilder::dynamic()
                    .can_sleep(false)
                    .gravity_scale(0.0)
            } else {
                RigidBodyBuilder::fixed()
            };
            let h = s.bodies.insert(builder.pose(at));
            for (local, shape) in &link.shapes {
                s.colliders.insert_with_parent(
                    ColliderBuilder::new(shape.clone())
                        .position(*local)
                        .density(HAND_DENSITY)
                        .friction(params.friction as f32)
                        .friction_combine_rule(CoefficientCombineRule::Average)
                        .restitution(0.0)
                        .collision_groups(InteractionGroups::new(
                            HAND_GROUP,
                            OBJECT_GROUP,
                            InteractionTestMode::And,
                        )),
                    h,
                    &mut s.bodies,
                );
            }
            handles.push(h);
        }
        let mut anchors = Vec::new();
        let mut coords: Vec<(RigidBodyHandle, f32)> = Vec::new();
        for (i, link) in rig.links.iter().enumerate() {
            let (Some(parent), Some(joint)) = (link.parent, &link.joint) else {
                continue;
            };
            if !moves(link) {
                continue;
            }
            // a finger's first joint hangs from its own copy of the fixed palm, so that each finger is
            // a separate multibody
            let parent_body = if moves(&rig.links[parent]) {
                handles[parent]
            } else {
                let at = *s.bodies[handles[parent]].position();
                let anchor = s.bodies.insert(RigidBodyBuilder::fixed().pose(at));
                anchors.push(anchor);
                anchor
            };
            // frame2 takes the joint axis to local x; frame1 = origin * frame2, so the relative pose
            // is origin * Rot(axis, q), the URDF convention
            let basis =
                RPose::from_rotation(Rotation::from_rotation_arc(Vector::X, vector(joint.axis)));
            let (locked, axis) = match joint.kind {
                RigJointKind::Revolute => (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX),
                RigJointKind::Prismatic => (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX),
            };
            let limit = params.torque_limits.of(&joint.name) as f32;
            let mut builder = GenericJointBuilder::new(locked)
                .local_frame1(pose(&joint.origin) * basis)
                .local_frame2(basis)
                .motor_model(axis, MotorModel::ForceBased)
                .motor_position(
                    axis,
                    targets[joint.dof] as f32,
                    params.drive.stiffness as f32,
                    params.drive.damping as f32,
                )
                .motor_max_force(axis, limit)
                .contacts_enabled(false);
            if joint.limits.0.is_finite() && joint.limits.1.is_finite() {
                builder = builder.limits(axis, [joint.limits.0 as f32, joint.limits.1 as f32]);
            }
            s.multibody_joints
                .insert(parent_body, handles[i], builder.build(), true)
                .ok_or_else(|| {
                    SimError::InvalidArgument(format!(
                        "joint {} closes a kinematic loop",
                        joint.name
                    ))
                })?;
            coords.push((handles[i], q[joint.dof] as f32));
        }
        for anchor in anchors {
            let Some(id) = s.multibody_joints.rigid_body_link(anchor).copied() else {
                continue;
            };
            let link_of: Vec<(usize, f32)> = coords
                .iter()
                .filter_map(|(h, v)| {
                    s.multibody_joints
                        .rigid_body_link(*h)
                        .filter(|l| l.multibody == id.multibody)
                        .map(|l| (l.id, *v))
                })
                .collect();
            if let Some(mb) = s.multibody_joints.get_multibody_mut(id.multibody) {
                let mut disp = vec![0.0f32; mb.ndofs()];
                for (link_id, v) in link_of {
                    if let Some(link) = mb.link(link_id) {
                        disp[link.assembly_id()] = v;
                    }
                }
                mb.apply_displacements(&disp);
                mb.armature_mut().fill(params.drive.armature as f32);
                mb.damping_mut().fill(0.0);
                mb.forward_kinematics(&s.bodies, true);
                mb.update_rigid_bodies(&mut s.bodies, true);
                scene.fingers.push(id.multibody);
            }
        }
        scene.held = rig
            .links
            .iter()
            .skip(1)
            .map(|l| l.joint.as_ref().filter(|_| !moves(l)).map(|j| q[j.dof]))
            .collect();
        scene.hand_bodies = handles;
        Ok(scene)
    }

    /// The object's centre of mass and orientation in the scene frame.
    pub fn object_pose(&self) -> RPose {
        let rb = &self.state.bodies[self.object];
        RPose::from_parts(rb.center_of_mass(), rb.position().rotation)
    }

    /// The object's mass (kg), from the density and the decomposition's volume.
    pub fn object_mass(&self) -> f64 {
        self.state.bodies[self.object].mass() as f64
    }

    /// World poses of the hand's bodies in rig order.
    pub fn hand_poses(&self) -> Vec<RPose> {
        self.hand_bodies
            .iter()
            .map(|&h| *self.state.bodies[h].position())
            .collect()
    }

    /// The hand's joint coordinates in rig order (body 1..): the multibodies' for the fingers, the
    /// grasp's for the held wrist.
    pub fn joint_coordinates(&self) -> Vec<f64> {
        let mbs = &self.state.multibody_joints;
        self.hand_bodies
            .iter()
            .skip(1)
            .zip(&self.held)
            .map(|(&h, held)| {
                held.or_else(|| {
                    let id = mbs.rigid_body_link(h)?;
                    let joint = mbs.get_multibody(id.multibody)?.link(id.id)?.joint();
                    let c = joint.coords();
                    let prismatic = joint.data.locked_axes.contains(JointAxesMask::ANG_X);
                    Some((if prismatic { c[0] } else { c[3] }) as f64)
                })
                .unwrap_or(f64::NAN)
            })
            .collect()
    }

    /// Hand-object collider pairs with at least one active contact after the last step.
    pub fn touching_pairs(&self) -> usize {
        self.state
            .narrow_phase
            .contact_pairs()
            .filter(|p| p.has_any_active_contact())
            .count()
    }

    /// Sets the object's linear and angular velocity to zero.
    pub fn stop_object(&mut self) {
        let rb = &mut self.state.bodies[self.object];
        rb.set_linvel(Vector::ZERO, true);
        rb.set_angvel(Vector::ZERO, true);
    }

    /// Saves the whole state.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot(self.state.clone())
    }

    /// Restores a saved state.
    pub fn restore(&mut self, snapshot: &Snapshot) {
        self.state = snapshot.0.clone();
    }

    /// Advances one time step.
    pub fn step(&mut self, object_step: ObjectStep) {
        let dt = self.integration.dt;
        let half_kick = |s: &mut State, h: RigidBodyHandle, a: [f64; 3]| {
            let rb = &mut s.bodies[h];
            let v = rb.linvel() + vector(a) * (0.5 * dt);
            rb.set_linvel(v, true);
        };
        match object_step {
            ObjectStep::Explicit { force, damping } => {
                let rb = &mut self.state.bodies[self.object];
                rb.apply_impulse(vector(force) * dt, true);
                let (linear, angular) = ObjectStep::keep(damping, dt as f64);
                let (v, w) = (rb.linvel() * linear as f32, rb.angvel() * angular as f32);
                rb.set_linvel(v, true);
                rb.set_angvel(w, true);
            }
            ObjectStep::Leapfrog { acceleration } => {
                half_kick(&mut self.state, self.object, acceleration)
            }
        }
        let s = &mut self.state;
        self.pipeline.step(
            Vector::ZERO,
            &self.integration,
            &mut s.islands,
            &mut s.broad_phase,
            &mut s.narrow_phase,
            &mut s.bodies,
            &mut s.colliders,
            &mut s.impulse_joints,
            &mut s.multibody_joints,
            &mut s.soft_bodies,
            &mut s.ccd,
            &(),
            &(),
        );
        if let ObjectStep::Leapfrog { acceleration } = object_step {
            half_kick(s, self.object, acceleration);
        }
        self.clamp_joint_speeds();
    }

    fn clamp_joint_speeds(&mut self) {
        let m = self.max_joint_velocity;
        for &id in &self.fingers {
            if let Some(mb) = self.state.multibody_joints.get_multibody_mut(id) {
                for v in mb.generalized_velocity_mut().iter_mut() {
                    *v = v.clamp(-m, m);
                }
            }
        }
    }
}

impl Physics for Scene {
    type Pose = RPose;
    type Snapshot = Snapshot;

    fn step(&mut self, object_step: ObjectStep) {
        Scene::step(self, object_step);
    }

    fn object_pose(&self) -> RPose {
        Scene::object_pose(self)
    }

    fn motion(start: &RPose, end: &RPose) -> (f64, f64) {
        (
            (end.translation - start.translation).length() as f64,
            crate::convert::rotation_angle_deg(start.rotation, end.rotation),
        )
    }

    fn object_mass(&self) -> f64 {
        Scene::object_mass(self)
    }

    fn stop_object(&mut self) {
        Scene::stop_object(self);
    }

    fn snapshot(&self) -> Snapshot {
        Scene::snapshot(self)
    }

    fn restore(&mut self, snapshot: &Snapshot) {
        Scene::restore(self, snapshot);
    }
}
