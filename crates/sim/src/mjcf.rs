//! One grasp's world as a MuJoCo scene (MJCF text): what the MuJoCo engine steps
//! (`crate::mujoco`) and what `gagrasp export-mjcf` writes for MuJoCo's own viewer or
//! `mujoco.MjModel.from_xml_path`. Plain text, so it needs no MuJoCo library to write.
//!
//! The scene is the Rapier one ([`crate::scene`]) in MuJoCo's terms, in the object's scene frame
//! ([`crate::frame`]):
//! - the object: a body with a free joint at the scene origin, one mesh geom per part of its
//!   convex decomposition (MuJoCo collides a mesh through its convex hull, which is the part), of
//!   the protocol's density, so that its mass is the density times the parts' volume;
//! - the hand: the rig's bodies ([`crate::rig`]) nested as the kinematic tree, each carrying its
//!   link's collision shapes (boxes, capsules, spheres and z-axis cylinders map one to one onto
//!   MuJoCo's primitives, meshes become mesh geoms, collided through their hull as in Rapier), of
//!   density [`HAND_DENSITY`]. The root sits at the grasp's root pose without a joint (welded to
//!   the world) and so do the wrist links, held at the grasp's angles (the anchor's 400 N m/rad
//!   wrist drive, see [`crate::scene`]); every finger joint is a hinge (or slide) with the URDF's
//!   limits, the protocol's armature and no passive damping, at the grasp's angle;
//! - hand links collide only with the object (`contype` / `conaffinity`), both with the protocol's
//!   friction (MuJoCo takes the larger of two geoms' frictions; they are equal), elliptic friction
//!   cones with [`IMPRATIO`], torsional friction ([`TORSIONAL_FRICTION`]), contacts as stiff as
//!   MuJoCo allows (`solref` time constant two time steps, critically damped; [`SUBSTEPS`]);
//! - gravity off, time step `dt / SUBSTEPS` ([`SUBSTEPS`]), the `implicitfast` integrator;
//! - one actuator per finger joint, its force clipped to the joint's torque limit (MuJoCo's
//!   `forcerange` clips the whole actuator force, stiffness and damping terms together, as the
//!   protocol says): a `motor` whose torque the engine computes each substep ([`Actuation::Torque`])
//!   or MuJoCo's own `position` actuator with `kp` = stiffness and `kv` = damping
//!   ([`Actuation::Position`], what an exported scene uses, so that it runs on its own);
//! - the keyframe `grasp`: the object at rest at the origin, the fingers at the grasp, and for
//!   position actuators the squeeze targets as controls.

use std::fmt::Write;

use hand::{HandModel, Pose, Shape};

use crate::error::{Result, SimError};
use crate::frame::SceneGrasp;
use crate::object::ObjectModel;
use crate::protocol::ProtocolParams;
use crate::rig::{is_wrist_joint, HandRig, RigJointKind, RigLink};

/// Density of the hand's collision shapes (kg/m^3), the Rapier scene's ([`crate::scene::HAND_DENSITY`]).
pub const HAND_DENSITY: f64 = crate::scene::HAND_DENSITY as f64;

/// MuJoCo steps per protocol step. MuJoCo's contacts are soft: a contact is a damped spring of
/// time constant `tau` (`solref`), which MuJoCo keeps at two time steps or more; the scene sets it
/// to two (critically damped), the stiffest MuJoCo allows. A loaded object sinks about `a tau^2`
/// into the fingers and creeps: at the protocol's 1/60 s (`tau` = 33 ms) that is most of the 2 cm
/// limit under `strict`'s 9.81 m/s^2. At 4 substeps (`tau` = 8.4 ms) GenDexGrasp's first 16 apple
/// grasps hold 16 (`isaac`) and 14 (`strict`) times (Rapier: 16 and 15); with MuJoCo's default 20
/// ms, 16 and 0. The rest of the protocol step (its damping and load) is applied once per
/// protocol step (see `crate::mujoco`). Rapier, whose contacts are hard, takes 8 substeps
/// ([`crate::scene::SOLVER_ITERATIONS`]).
pub const SUBSTEPS: usize = 4;

/// MuJoCo's ratio of frictional to normal constraint impedance (`impratio`, default 1): soft
/// friction lets a squeezed object creep out of the fingers; MuJoCo's documentation recommends a
/// larger ratio with elliptic cones for grasping. With MuJoCo's default contacts, GenDexGrasp's
/// first 64 apple grasps hold 60 times under `isaac` at 1, 61 at 10 (Rapier 63).
pub const IMPRATIO: f64 = 10.0;

/// Torsional friction (m): the torque a contact resists about its normal, per newton of normal
/// force (MuJoCo's `condim` 4, its default coefficient), the soft-finger contact model of grasp
/// analysis. Rapier resists the same turn through its manifolds: its friction model adds a twist
/// constraint per contact manifold of two or more points, bounded by the friction times the
/// points' normal impulses and their distances from the manifold's centre. MuJoCo's convex
/// collider gives one point per pair of convex shapes, so without it (`condim` 3) nothing but the
/// spread of the fingers stops the object turning about a contact: of 128 grasps of the
/// `strict`-validated set (16 each of eight objects, every one holding in Rapier's perturbed runs)
/// MuJoCo holds 102 under `strict` with `condim` 3 and 117 with 4, most of the difference being
/// objects turned past the 15 degree limit (docs/results/engines.md). MuJoCo's `multiccd` (several
/// points per convex pair) and `noslip` iterations change nothing there, harder `solimp` makes it
/// worse (94).
pub const TORSIONAL_FRICTION: f64 = 0.005;

/// MuJoCo's scratch memory per world (the arena holds the contacts and the constraint solver).
const ARENA: &str = "32M";

/// How the finger joints are driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Actuation {
    /// `motor` actuators: the engine sets each torque every substep (the protocol's implicit PD
    /// drive, see `crate::mujoco`).
    Torque,
    /// MuJoCo's `position` actuators (`kp`, `kv`, `forcerange`), the squeeze targets as controls.
    Position,
}

/// A finger joint of the scene, in MuJoCo's joint (and `qpos`) order.
#[derive(Debug, Clone, PartialEq)]
pub struct DrivenJoint {
    /// The joint's name (also its actuator's).
    pub name: String,
    /// Its coordinate in the grasp's joint vector.
    pub dof: usize,
    /// The squeeze target (rad or m).
    pub target: f64,
    /// The torque limit (N m).
    pub limit: f64,
}

/// A scene: the MJCF text and the finger joints in MuJoCo's order.
#[derive(Debug, Clone, PartialEq)]
pub struct Mjcf {
    pub xml: String,
    pub joints: Vec<DrivenJoint>,
}

/// What one grasp's world is made of.
#[derive(Clone, Copy)]
pub struct GraspWorld<'a> {
    pub params: &'a ProtocolParams,
    pub object: &'a ObjectModel,
    pub hand: &'a HandModel,
    pub rig: &'a HandRig,
    /// The grasp, joints within their limits, in the scene frame.
    pub grasp: &'a SceneGrasp,
    /// The drive target of every joint coordinate (the squeeze's, [`crate::squeeze`]).
    pub targets: &'a [f64],
}

/// The scene of one grasp; `title` goes into the model's name and a leading comment.
pub fn grasp_scene(world: &GraspWorld, actuation: Actuation, title: &str) -> Result<Mjcf> {
    let GraspWorld {
        params,
        object,
        hand,
        rig,
        grasp,
        targets,
    } = *world;
    let poses = hand.link_poses(grasp.as_slice())?;
    let q = grasp.joints();
    if targets.len() != q.len() {
        return Err(SimError::InvalidArgument(format!(
            "{} drive targets for {} joints",
            targets.len(),
            q.len()
        )));
    }
    let names = hand.tree().links();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); rig.links.len()];
    for (i, link) in rig.links.iter().enumerate() {
        if let Some(p) = link.parent {
            children[p].push(i);
        }
    }
    let mut assets = String::new();
    let mut body = String::new();
    let mut joints = Vec::new();
    let mut actuators = String::new();
    let mut qpos = String::new();
    // the hand, depth first from the root
    let root = rig
        .links
        .iter()
        .position(|l| l.parent.is_none())
        .ok_or_else(|| SimError::InvalidArgument("the hand rig has no root".into()))?;
    let mut stack = vec![(root, 0usize, false)];
    while let Some((i, depth, closing)) = stack.pop() {
        let pad = "  ".repeat(depth + 2);
        if closing {
            writeln!(body, "{pad}</body>").ok();
            continue;
        }
        let link = &rig.links[i];
        let name = &names[link.hand_link].name;
        let moving = link
            .joint
            .as_ref()
            .filter(|j| !is_wrist_joint(&j.name) && link.parent.is_some());
        let at = match (link.parent, moving) {
            (None, _) => poses[link.hand_link],
            (Some(_), Some(j)) => j.origin,
            (Some(p), None) => poses[rig.links[p].hand_link]
                .inverse()
                .compose(&poses[link.hand_link]),
        };
        writeln!(body, "{pad}<body name=\"{name}\" {}>", placement(&at)).ok();
        if let Some(j) = moving {
            let kind = match j.kind {
                RigJointKind::Revolute => "hinge",
                RigJointKind::Prismatic => "slide",
            };
            let range = if j.limits.0.is_finite() && j.limits.1.is_finite() {
                format!(" range=\"{} {}\"", j.limits.0, j.limits.1)
            } else {
                String::new()
            };
            writeln!(
                body,
                "{pad}  <joint name=\"{}\" type=\"{kind}\" axis=\"{}\"{range}/>",
                j.name,
                triple(j.axis)
            )
            .ok();
            let limit = params.torque_limits.of(&j.name);
            let target = targets[j.dof];
            let drive = &params.drive;
            match actuation {
                Actuation::Torque => writeln!(
                    actuators,
                    "    <motor name=\"{0}\" joint=\"{0}\" forcerange=\"{1} {2}\"/>",
                    j.name, -limit, limit
                ),
                Actuation::Position => writeln!(
                    actuators,
                    "    <position name=\"{0}\" joint=\"{0}\" kp=\"{1}\" kv=\"{2}\" forcerange=\"{3} {4}\"/>",
                    j.name, drive.stiffness, drive.damping, -limit, limit
                ),
            }
            .ok();
            write!(qpos, " {}", q[j.dof]).ok();
            joints.push(DrivenJoint {
                name: j.name.clone(),
                dof: j.dof,
                target,
                limit,
            });
        }
        link_geoms(&mut body, &mut assets, &pad, name, link)?;
        stack.push((i, depth, true));
        for &c in children[i].iter().rev() {
            stack.push((c, depth + 1, false));
        }
    }
    let ctrl: Vec<String> = joints
        .iter()
        .map(|j| match actuation {
            Actuation::Torque => "0".to_string(),
            Actuation::Position => j.target.to_string(),
        })
        .collect();
    let hand = HandXml {
        assets,
        body,
        actuators,
        qpos,
        ctrl: ctrl.join(" "),
    };
    Ok(Mjcf {
        xml: document(params, object, &hand, title),
        joints,
    })
}

/// The scene of the object alone (no hand, no actuator): the free-object calibration.
pub fn object_scene(params: &ProtocolParams, object: &ObjectModel, title: &str) -> String {
    document(params, object, &HandXml::default(), title)
}

/// The hand's share of a scene's text.
#[derive(Default)]
struct HandXml {
    assets: String,
    body: String,
    actuators: String,
    /// The finger joints' keyframe positions, each preceded by a space.
    qpos: String,
    ctrl: String,
}

/// The whole MJCF document: options, defaults, the object, the hand, the keyframe.
fn document(params: &ProtocolParams, object: &ObjectModel, hand: &HandXml, title: &str) -> String {
    let mut assets = String::new();
    let mut body = String::new();
    writeln!(
        body,
        "    <body name=\"object\">\n      <freejoint name=\"object\"/>"
    )
    .ok();
    for (k, part) in object.decomposition().parts.iter().enumerate() {
        let vertices: Vec<String> = part
            .iter()
            .map(|p| format!("{} {} {}", p[0], p[1], p[2]))
            .collect();
        writeln!(
            assets,
            "    <mesh name=\"object_part{k}\" vertex=\"{}\"/>",
            vertices.join(" ")
        )
        .ok();
        writeln!(
            body,
            "      <geom class=\"object\" type=\"mesh\" mesh=\"object_part{k}\"/>"
        )
        .ok();
    }
    body.push_str("    </body>\n");
    let dt = params.dt / SUBSTEPS as f64;
    let title = title.replace(['"', '<', '>', '&', '-'], "_");
    let friction = format!("{} {TORSIONAL_FRICTION} 0.0001", params.friction);
    let mut xml = String::new();
    writeln!(xml, "<!-- {title} -->").ok();
    writeln!(xml, "<mujoco model=\"{title}\">").ok();
    writeln!(
        xml,
        "  <compiler angle=\"radian\" autolimits=\"true\" boundmass=\"1e-6\" boundinertia=\"1e-12\"/>"
    )
    .ok();
    writeln!(
        xml,
        "  <option timestep=\"{dt}\" gravity=\"0 0 0\" integrator=\"implicitfast\" cone=\"elliptic\" impratio=\"{IMPRATIO}\"/>"
    )
    .ok();
    writeln!(xml, "  <size memory=\"{ARENA}\"/>").ok();
    writeln!(xml, "  <statistic center=\"0 0 0\" extent=\"0.3\"/>").ok();
    writeln!(xml, "  <default>").ok();
    writeln!(
        xml,
        "    <joint armature=\"{}\" damping=\"0\"/>",
        params.drive.armature
    )
    .ok();
    writeln!(xml, "    <default class=\"hand\">\n      <geom contype=\"1\" conaffinity=\"2\" density=\"{HAND_DENSITY}\" friction=\"{friction}\" rgba=\"0.8 0.65 0.55 1\"/>\n    </default>").ok();
    writeln!(xml, "    <default class=\"object\">\n      <geom contype=\"2\" conaffinity=\"1\" density=\"{}\" friction=\"{friction}\" rgba=\"0.4 0.6 0.9 1\"/>\n    </default>", params.object_density).ok();
    writeln!(xml, "    <geom solref=\"{} 1\" condim=\"4\"/>", 2.0 * dt).ok();
    writeln!(xml, "  </default>").ok();
    writeln!(xml, "  <asset>\n{assets}{}  </asset>", hand.assets).ok();
    writeln!(xml, "  <worldbody>\n    <light pos=\"0 0 1\" dir=\"0 0 -1\" directional=\"true\"/>\n{body}{}  </worldbody>", hand.body).ok();
    if !hand.actuators.is_empty() {
        writeln!(xml, "  <actuator>\n{}  </actuator>", hand.actuators).ok();
    }
    let ctrl = if hand.ctrl.is_empty() {
        String::new()
    } else {
        format!(" ctrl=\"{}\"", hand.ctrl)
    };
    writeln!(
        xml,
        "  <keyframe>\n    <key name=\"grasp\" qpos=\"0 0 0 1 0 0 0{}\"{ctrl}/>\n  </keyframe>",
        hand.qpos
    )
    .ok();
    xml.push_str("</mujoco>\n");
    xml
}

/// The geoms of one rig link (and the mesh assets they use).
fn link_geoms(
    body: &mut String,
    assets: &mut String,
    pad: &str,
    name: &str,
    link: &RigLink,
) -> Result<()> {
    for (k, (at, shape)) in link.geometry.iter().enumerate() {
        let place = placement(at);
        let geom = match shape {
            Shape::Box { half_extents } => {
                format!("type=\"box\" size=\"{}\"", triple(*half_extents))
            }
            Shape::Cylinder { radius, length } => {
                format!("type=\"cylinder\" size=\"{radius} {}\"", length / 2.0)
            }
            Shape::Capsule { radius, length } => {
                format!("type=\"capsule\" size=\"{radius} {}\"", length / 2.0)
            }
            Shape::Sphere { radius } => format!("type=\"sphere\" size=\"{radius}\""),
            Shape::Mesh { mesh, .. } => {
                if mesh.vertices().len() < 4 {
                    return Err(SimError::Decomposition {
                        object: format!("hand link mesh {}", mesh.name()),
                        reason: "its vertices span no volume".into(),
                    });
                }
                let vertices: Vec<String> = mesh.vertices().iter().map(|&v| triple(v)).collect();
                writeln!(
                    assets,
                    "    <mesh name=\"{name}_{k}\" vertex=\"{}\"/>",
                    vertices.join(" ")
                )
                .ok();
                format!("type=\"mesh\" mesh=\"{name}_{k}\"")
            }
        };
        writeln!(body, "{pad}  <geom class=\"hand\" {geom} {place}/>").ok();
    }
    Ok(())
}

/// `pos` and `xyaxes` (the frame's x and y axes in the parent frame) of a pose.
fn placement(p: &Pose) -> String {
    let r = &p.rotation;
    format!(
        "pos=\"{}\" xyaxes=\"{} {} {} {} {} {}\"",
        triple(p.translation),
        r[0][0],
        r[1][0],
        r[2][0],
        r[0][1],
        r[1][1],
        r[2][1]
    )
}

fn triple(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}
