//! The two pinned variants of the success test (docs/protocol.md) as data.
//!
//! `isaac` reproduces GenDexGrasp's Isaac Gym test with GAGrasp's 60 push steps; `strict` is this
//! project's own: water-density object, rubber-on-plastic friction, no damping during the load, the
//! real hand's actuator torques, gravity-sized loads with a reset before each direction.

use serde::{Deserialize, Serialize};

/// The revision of the test's implementation, raised whenever the verdict of some grasp may change
/// (caches of scores key on it). Revision 2: scene frame, loads at the centre of mass, the
/// evaluation grid, the clean verdict. Revision 3: the built-in hand's surface is the real hand's
/// meshes and its distal links collide with them (`hand::HandModel::shadowhand`).
pub const EVALUATOR_REVISION: u32 = 3;

/// Which variant of the test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Protocol {
    /// GenDexGrasp's Isaac Gym test (the anchor).
    Isaac,
    /// This project's stricter variant.
    Strict,
}

impl Protocol {
    /// Both variants, in the order the command line lists them.
    pub const ALL: [Protocol; 2] = [Protocol::Isaac, Protocol::Strict];

    /// One line on the variant.
    pub fn help(self) -> &'static str {
        match self {
            Protocol::Isaac => "GenDexGrasp's Isaac Gym test (the paper's anchor)",
            Protocol::Strict => "The project's stricter test: real object density, friction 1, actuator torque limits, 9.81 m/s^2",
        }
    }

    /// The variant's lower-case name, as used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Protocol::Isaac => "isaac",
            Protocol::Strict => "strict",
        }
    }

    /// Parses `isaac` or `strict`.
    pub fn parse(s: &str) -> Option<Protocol> {
        match s {
            "isaac" => Some(Protocol::Isaac),
            "strict" => Some(Protocol::Strict),
            _ => None,
        }
    }

    /// The variant's parameters with `push_steps` steps per direction (60 is GAGrasp's, 50 GenDexGrasp's code).
    pub fn params(self, push_steps: usize) -> ProtocolParams {
        let isaac_damping = Damping {
            linear: 10.0,
            angular: 100.0,
        };
        let common = ProtocolParams {
            protocol: self,
            dt: 1.0 / 60.0,
            settle_steps: 200,
            push_steps,
            object_density: 10_000.0,
            friction: 10.0,
            settle_damping: isaac_damping,
            load_damping: isaac_damping,
            drive: Drive {
                stiffness: 400.0,
                damping: 400.0,
                max_velocity: 0.8,
                armature: 0.01,
            },
            torque_limits: TorqueLimits::Urdf,
            load: Load::ForcePerVolume(5000.0),
            reset_each_direction: false,
            max_displacement: 0.02,
            max_rotation_deg: None,
            max_penetration_mm: MAX_PENETRATION_MM,
            squeeze: Squeeze {
                contact_distance: 0.005,
                push_distance: 0.2,
                learning_rate: 0.5,
            },
        };
        match self {
            Protocol::Isaac => common,
            Protocol::Strict => ProtocolParams {
                object_density: 1000.0,
                friction: 1.0,
                load_damping: Damping {
                    linear: 0.0,
                    angular: 0.0,
                },
                torque_limits: TorqueLimits::RealHand,
                load: Load::Acceleration(9.81),
                reset_each_direction: true,
                max_rotation_deg: Some(15.0),
                ..common
            },
        }
    }
}

/// Object velocity damping coefficients (1/s), applied PhysX-style (see [`crate::load`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Damping {
    pub linear: f64,
    pub angular: f64,
}

/// The joints' position drive: `tau = k (q* - q) - d q'`, clipped to the joint's torque limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Drive {
    /// `k`, N m / rad.
    pub stiffness: f64,
    /// `d`, N m s / rad.
    pub damping: f64,
    /// Joint speed clamp, rad/s.
    pub max_velocity: f64,
    /// Added rotor inertia per joint, kg m^2.
    pub armature: f64,
}

/// Where the drive's torque limit comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TorqueLimits {
    /// The URDF effort limits the anchor leaves in place: 5 N m for the wrist, 100 N m for the fingers.
    Urdf,
    /// The real ShadowHand's actuator limits ([`real_hand_torque`]).
    RealHand,
}

impl TorqueLimits {
    /// The limit (N m) of the joint called `name`.
    pub fn of(self, name: &str) -> f64 {
        match self {
            TorqueLimits::Urdf => {
                if name.starts_with("WR") {
                    5.0
                } else {
                    100.0
                }
            }
            TorqueLimits::RealHand => real_hand_torque(name),
        }
    }
}

/// The real hand's actuator torque limit (N m) per URDF joint name, from the actuator force ranges of
/// gymnasium-robotics' MuJoCo ShadowHand (whose names are shifted by one). Unknown names get 0.9.
pub fn real_hand_torque(name: &str) -> f64 {
    match name {
        "THJ5" => 2.3722,
        "THJ4" => 1.45,
        "THJ3" | "THJ2" => 0.99,
        "THJ1" => 0.81,
        "WRJ2" => 4.785,
        "WRJ1" => 2.175,
        "FFJ2" | "FFJ1" | "MFJ2" | "MFJ1" | "RFJ2" | "RFJ1" | "LFJ2" | "LFJ1" => 0.7245,
        _ => 0.9,
    }
}

/// The load applied to the object in each push direction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Load {
    /// A force of `value × mesh volume` newtons at the object's centre of mass (the anchor's 5000).
    ForcePerVolume(f64),
    /// A uniform acceleration (m/s^2) of the whole object, like gravity.
    Acceleration(f64),
}

impl Load {
    /// The same kind of load, `factor` times as strong.
    pub fn scaled(self, factor: f64) -> Load {
        match self {
            Load::ForcePerVolume(v) => Load::ForcePerVolume(v * factor),
            Load::Acceleration(a) => Load::Acceleration(a * factor),
        }
    }
}

/// The closure squeeze: one Adam step on the finger joints that pushes the hand surface points near the
/// object along their normals.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Squeeze {
    /// Points with signed distance below this (m) are pushed.
    pub contact_distance: f64,
    /// The target moves each such point this far (m) along its outward normal.
    pub push_distance: f64,
    /// Adam's learning rate (its first step moves each joint with a gradient by about this much, rad).
    pub learning_rate: f64,
}

/// Every number of one variant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ProtocolParams {
    pub protocol: Protocol,
    /// Time step, s.
    pub dt: f64,
    /// Steps holding the squeeze target before the first push.
    pub settle_steps: usize,
    /// Steps per push direction.
    pub push_steps: usize,
    /// Object density, kg/m^3 (mass = density × volume of the convex decomposition).
    pub object_density: f64,
    /// Friction coefficient of both bodies.
    pub friction: f64,
    /// Object damping while settling.
    pub settle_damping: Damping,
    /// Object damping while loaded.
    pub load_damping: Damping,
    pub drive: Drive,
    pub torque_limits: TorqueLimits,
    pub load: Load,
    /// `true`: the whole scene returns to its settled state before each direction; `false`: the six
    /// directions run back to back.
    pub reset_each_direction: bool,
    /// Success needs the displacement over each direction below this (m).
    pub max_displacement: f64,
    /// When set, success also needs the rotation over each direction below this (degrees).
    pub max_rotation_deg: Option<f64>,
    /// A successful grasp is clean when its hand lies at most this deep inside the object (mm).
    pub max_penetration_mm: f64,
    pub squeeze: Squeeze,
}

/// The default depth (mm) of the hand inside the object up to which a successful grasp is clean
/// (docs/protocol.md, "Clean success"; DexGraspNet and BODex hold their data under about 1 mm).
pub const MAX_PENETRATION_MM: f64 = 2.0;

/// Simulation steps per push direction by default: the GAGrasp paper's 60 (GenDexGrasp's code
/// uses 50).
pub const PUSH_STEPS: usize = 60;

/// The six push directions in the anchor's order: +x, -x, +y, -y, +z, -z.
pub const DIRECTIONS: [[f64; 3]; 6] = [
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, -1.0],
];
