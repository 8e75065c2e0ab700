//! Holding with margin. The physics test is chaotic for marginal grasps: a 0.1 mm shift of the root
//! flips a fifth to a third of the `strict` verdicts of grasps accepted by one run (docs/hand.md).
//! A grasp that the training set keeps must therefore pass `strict` as written and in every one of
//! a few perturbed runs: the root moved by 1 mm, the root turned by 1 degree, every joint closed by
//! 0.01 rad, and the load raised by a fifth. The runs stop at the first failure; the record keeps
//! each run's verdict and the largest displacement over those run, so the margin of every grasp is
//! on file.

use geom::vec3::Vec3;
use hand::pose::{axis_angle, IDENTITY};
use hand::{HandModel, Pose};
use serde::{Deserialize, Serialize};
use sim::protocol::ProtocolParams;
use sim::{Engine, Evaluator, ObjectModel, Protocol};

use crate::accept::{round, SimVerdict};
use crate::error::Result;

/// The size of each perturbation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MarginConfig {
    /// Root translation (m), along `(1, 1, 1) / sqrt(3)` of the object frame.
    pub root_shift_m: f64,
    /// Rotation of the whole hand (degrees) about `(1, -1, 1) / sqrt(3)` of the object frame through
    /// the object's centre of mass (about the root, 0.25 m behind the finger tips, a degree would move
    /// them 4 mm).
    pub root_turn_deg: f64,
    /// Added to every joint (rad), then clamped into the limits.
    pub joint_shift_rad: f64,
    /// Factor on the `strict` load.
    pub load_factor: f64,
}

impl Default for MarginConfig {
    fn default() -> Self {
        MarginConfig {
            root_shift_m: 0.001,
            root_turn_deg: 1.0,
            joint_shift_rad: 0.01,
            load_factor: 1.2,
        }
    }
}

/// One perturbed `strict` run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerturbedRun {
    /// `root shift`, `root turn`, `joints closed` or `heavier load`.
    pub perturbation: String,
    pub success: bool,
    pub max_displacement_m: f64,
}

/// The perturbed runs of one grasp, in order, up to the first failure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarginRecord {
    pub runs: Vec<PerturbedRun>,
    /// Every run passed.
    pub held: bool,
    /// Largest displacement over the runs made (m); the protocol's limit is 0.02.
    pub worst_displacement_m: f64,
}

/// The perturbations, with the `strict` evaluator under the heavier load (the plain `strict`
/// evaluator is the caller's, [`MarginTest::run`]).
pub struct MarginTest {
    config: MarginConfig,
    heavier: Evaluator,
}

impl MarginTest {
    /// The perturbed runs on `engine`.
    pub fn new(
        hand: &HandModel,
        push_steps: usize,
        config: MarginConfig,
        engine: Engine,
    ) -> Result<Self> {
        let params = Protocol::Strict.params(push_steps);
        let heavier = ProtocolParams {
            load: params.load.scaled(config.load_factor),
            ..params
        };
        Ok(MarginTest {
            config,
            heavier: Evaluator::with_params(heavier, hand.clone())?.on(engine)?,
        })
    }

    /// Runs the perturbations of `grasp` (a stored grasp: orthonormal 6D rotation, joints in limits)
    /// until one fails; `strict` is the unperturbed protocol's evaluator.
    pub fn run(&self, strict: &Evaluator, object: &ObjectModel, grasp: &[f64]) -> MarginRecord {
        let hand = strict.hand();
        let c = self.config;
        let s = 1.0 / 3f64.sqrt();
        let cases: [(&str, Vec<f64>, &Evaluator); 4] = [
            ("root shift", shifted(grasp, c.root_shift_m), strict),
            (
                "root turn",
                turned(
                    grasp,
                    [s, -s, s],
                    c.root_turn_deg.to_radians(),
                    object.frame().centre_of_mass(),
                ),
                strict,
            ),
            (
                "joints closed",
                closed(hand, grasp, c.joint_shift_rad),
                strict,
            ),
            ("heavier load", grasp.to_vec(), &self.heavier),
        ];
        let mut runs = Vec::with_capacity(cases.len());
        for (name, g, evaluator) in cases {
            let verdict = SimVerdict::from(&evaluator.evaluate_one(object, 0, &g));
            let success = verdict.success;
            runs.push(PerturbedRun {
                perturbation: name.into(),
                success,
                max_displacement_m: verdict.max_displacement_m,
            });
            if !success {
                break;
            }
        }
        let held = runs.iter().all(|r| r.success);
        let worst = runs
            .iter()
            .map(|r| r.max_displacement_m)
            .fold(0.0, f64::max);
        MarginRecord {
            runs,
            held,
            worst_displacement_m: round(worst, 1e-6),
        }
    }
}

/// The hand moved by `by` (m) along `(1, 1, 1) / sqrt(3)`.
fn shifted(grasp: &[f64], by: f64) -> Vec<f64> {
    let step = by / 3f64.sqrt();
    Pose {
        rotation: IDENTITY,
        translation: [step; 3],
    }
    .carry_grasp(grasp)
}

/// The hand turned by `angle` about the unit `axis` through `centre`:
/// `x -> T (x - c) + c`, so `R' = T R`, `t' = c + T (t - c)`.
pub(crate) fn turned(grasp: &[f64], axis: Vec3, angle: f64, centre: Vec3) -> Vec<f64> {
    let rotation = axis_angle(axis, angle);
    let about = Pose {
        rotation,
        translation: [0.0; 3],
    };
    let back = about.apply(centre);
    Pose {
        rotation,
        translation: std::array::from_fn(|k| centre[k] - back[k]),
    }
    .carry_grasp(grasp)
}

fn closed(hand: &HandModel, grasp: &[f64], by: f64) -> Vec<f64> {
    let mut g = grasp.to_vec();
    for v in &mut g[9..] {
        *v += by;
    }
    hand.limits().clamp(&mut g[9..]);
    g
}
