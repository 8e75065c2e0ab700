//! The test proper: settle with the squeeze target held, then the six loads, and the success rule,
//! on any engine's world ([`Physics`]).
//!
//! Early stop ([`Pushes::UntilFailure`], what the evaluator runs): success needs every direction under
//! its limits, so the first direction that breaks one decides the verdict (a failure), and the
//! remaining directions are not run. Their displacement and rotation are NaN (`null` in the JSON
//! report) and [`PushOutcome::pushes_run`] says how many ran. The directions that do run are the same
//! steps from the same state as without the stop, so every verdict is unchanged.

use serde::{Deserialize, Serialize};

use crate::object::ObjectModel;
use crate::physics::{ObjectStep, Physics};
use crate::protocol::{Load, ProtocolParams, DIRECTIONS};

/// What happened to the object in the six directions.
#[derive(Debug, Clone, PartialEq)]
pub struct PushOutcome {
    /// Displacement of the object's centre of mass over each direction (m), indexed as
    /// [`DIRECTIONS`] (the input frame's `+x, -x, +y, -y, +z, -z`); NaN for the directions after
    /// the first failed one (not run). The directions run in the order of
    /// [`crate::frame::SceneFrame::loads`].
    pub displacement_m: [f64; 6],
    /// Rotation of the object over each direction (degrees); NaN where not run.
    pub rotation_deg: [f64; 6],
    /// Directions run: 6, or the position of the first failed direction in the run order plus one.
    pub pushes_run: usize,
    /// Every displacement (and, where the variant checks it, every rotation) under its limit.
    pub success: bool,
}

/// The object step of one load step in direction `dir`.
fn load_step(
    params: &ProtocolParams,
    object: &ObjectModel,
    mass: f64,
    dir: [f64; 3],
) -> ObjectStep {
    let d = params.load_damping;
    match params.load {
        Load::ForcePerVolume(k) => ObjectStep::Explicit {
            force: dir.map(|c| c * k * object.mesh_volume()),
            damping: d,
        },
        Load::Acceleration(a) if d.linear == 0.0 && d.angular == 0.0 => ObjectStep::Leapfrog {
            acceleration: dir.map(|c| c * a),
        },
        Load::Acceleration(a) => ObjectStep::Explicit {
            force: dir.map(|c| c * a * mass),
            damping: d,
        },
    }
}

/// The object step of one settle step: no load, the object damped as the variant says.
pub fn settle_step(params: &ProtocolParams) -> ObjectStep {
    ObjectStep::Explicit {
        force: [0.0; 3],
        damping: params.settle_damping,
    }
}

/// How far the object moved while the fingers closed on it, before any load: the squeeze drives
/// every finger with a surface point near the object up to half a radian further in, so the grasp
/// the loads test is the settled one, and a large motion here says the written grasp was not where
/// the object ends up held.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SettleMotion {
    /// Displacement of the object's centre of mass over the settle (m).
    pub displacement_m: f64,
    /// Rotation of the object over the settle (degrees).
    pub rotation_deg: f64,
}

/// Settles `scene` for the variant's settle steps ([`settle_step`] each) and says how far the
/// object moved.
pub fn settle<S: Physics>(params: &ProtocolParams, scene: &mut S) -> SettleMotion {
    let start = scene.object_pose();
    let rest = settle_step(params);
    for _ in 0..params.settle_steps {
        scene.step(rest);
    }
    if params.reset_each_direction {
        scene.stop_object();
    }
    let (displacement_m, rotation_deg) = S::motion(&start, &scene.object_pose());
    SettleMotion {
        displacement_m,
        rotation_deg,
    }
}

/// How many of the six directions [`push_test`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pushes {
    /// Up to and including the first direction that fails (the verdict is then decided).
    UntilFailure,
    /// All six, whatever happens (for calibration and studies of the displacements).
    All,
}

/// Whether one direction's displacement (m) and rotation (degrees) are within the variant's limits.
fn holds(params: &ProtocolParams, displacement: f64, rotation: f64) -> bool {
    displacement < params.max_displacement
        && params.max_rotation_deg.is_none_or(|limit| rotation < limit)
}

/// Runs the loads on a settled scene, back to back (`isaac`) or each from the settled state
/// (`strict`), as many as `pushes` says (see the module docs), and applies the success rule.
pub fn push_test<S: Physics>(
    params: &ProtocolParams,
    object: &ObjectModel,
    scene: &mut S,
    pushes: Pushes,
) -> PushOutcome {
    let settled = params.reset_each_direction.then(|| scene.snapshot());
    let mass = scene.object_mass();
    let mut displacement_m = [f64::NAN; 6];
    let mut rotation_deg = [f64::NAN; 6];
    let mut pushes_run = 0;
    for (run, &(k, dir)) in object.frame().loads().iter().enumerate() {
        if let Some(s) = &settled {
            scene.restore(s);
        }
        let start = scene.object_pose();
        let step = load_step(params, object, mass, dir);
        for _ in 0..params.push_steps {
            scene.step(step);
        }
        let end = scene.object_pose();
        (displacement_m[k], rotation_deg[k]) = S::motion(&start, &end);
        pushes_run = run + 1;
        if pushes == Pushes::UntilFailure && !holds(params, displacement_m[k], rotation_deg[k]) {
            break;
        }
    }
    let success = pushes_run == DIRECTIONS.len()
        && displacement_m
            .iter()
            .zip(&rotation_deg)
            .all(|(&d, &r)| holds(params, d, r));
    PushOutcome {
        displacement_m,
        rotation_deg,
        pushes_run,
        success,
    }
}
