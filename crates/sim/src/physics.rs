//! What the test needs from a physics engine, and which engines this build has.
//!
//! The protocol ([`crate::protocol`]), the scene frame ([`crate::frame`]), the squeeze targets
//! ([`crate::squeeze`]), the contact measures ([`crate::contact`]), the settle-and-push sequence
//! ([`crate::trial`]) and the report are the same for every engine; an engine only steps one
//! grasp's world ([`Physics`]). Two engines exist: Rapier ([`crate::scene::Scene`], always built)
//! and MuJoCo (`crate::mujoco`, behind the `mujoco` cargo feature).

use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};
use crate::protocol::Damping;

/// The physics engine that steps the test.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// Rapier 0.36 (pure Rust, every build).
    #[default]
    Rapier,
    /// MuJoCo 3.17 through mujoco-rs (builds with the `mujoco` feature).
    Mujoco,
}

impl Engine {
    /// Both engines, in the order the command line lists them.
    pub const ALL: [Engine; 2] = [Engine::Rapier, Engine::Mujoco];

    /// The engine's lower-case name, as used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Engine::Rapier => "rapier",
            Engine::Mujoco => "mujoco",
        }
    }

    /// Parses `rapier` or `mujoco`.
    pub fn parse(s: &str) -> Option<Engine> {
        Engine::ALL.into_iter().find(|e| e.name() == s)
    }

    /// One line on the engine.
    pub fn help(self) -> &'static str {
        match self {
            Engine::Rapier => "Rapier (pure Rust, every build)",
            Engine::Mujoco => {
                "MuJoCo 3.17 (the field's simulator; a build with `--features mujoco`, see the README)"
            }
        }
    }

    /// Whether this build carries the engine.
    pub fn is_available(self) -> bool {
        match self {
            Engine::Rapier => true,
            Engine::Mujoco => cfg!(feature = "mujoco"),
        }
    }

    /// `Ok` when this build carries the engine, else [`Engine::unavailable`].
    pub fn check_available(self) -> Result<()> {
        if self.is_available() {
            Ok(())
        } else {
            Err(self.unavailable())
        }
    }

    /// The error of a build that lacks the engine, saying how to get it.
    pub fn unavailable(self) -> SimError {
        SimError::InvalidArgument(format!(
            "engine {} is not in this build: build with `cargo build --release --features \
             mujoco` after `eval \"$(scripts/mujoco-env.sh)\"` (README, \"MuJoCo\")",
            self.name()
        ))
    }
}

impl std::fmt::Display for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How the object's velocity advances in one step, besides contacts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectStep {
    /// PhysX's order: `v <- (v + F/m dt) max(0, 1 - c dt)` and `w <- w max(0, 1 - c_w dt)` with `F`
    /// applied at the object's centre of mass, then the solve.
    Explicit { force: [f64; 3], damping: Damping },
    /// Kick-drift-kick for a uniform acceleration `a`: `v += a dt / 2`, solve and drift, `v += a dt / 2`.
    /// A free body then moves exactly `a t^2 / 2`.
    Leapfrog { acceleration: [f64; 3] },
}

impl ObjectStep {
    /// The velocity factors `max(0, 1 - c dt)` (linear, angular) of an explicit step of `dt` s.
    pub fn keep(damping: Damping, dt: f64) -> (f64, f64) {
        let keep = |c: f64| (1.0 - c * dt).max(0.0);
        (keep(damping.linear), keep(damping.angular))
    }
}

/// One grasp's world as the test drives it: steps, the object's pose, a reset.
pub trait Physics {
    /// The object's pose (centre of mass and orientation) in the engine's own types.
    type Pose: Copy;
    /// A saved state.
    type Snapshot;

    /// Advances one protocol time step.
    fn step(&mut self, object_step: ObjectStep);
    /// The object's centre of mass and orientation in the scene frame.
    fn object_pose(&self) -> Self::Pose;
    /// How far (m) the centre of mass moved and by how much (degrees) the object turned from
    /// `start` to `end`.
    fn motion(start: &Self::Pose, end: &Self::Pose) -> (f64, f64);
    /// The object's mass (kg), from the density and the decomposition's volume.
    fn object_mass(&self) -> f64;
    /// Sets the object's linear and angular velocity to zero.
    fn stop_object(&mut self);
    /// Saves the whole state.
    fn snapshot(&self) -> Self::Snapshot;
    /// Restores a saved state.
    fn restore(&mut self, snapshot: &Self::Snapshot);
}
