//! Acceptance of optimised grasps: an energy pre-filter (cheap), then the physics tests, each run
//! only when the previous passed, the most selective first: clean `strict`, `isaac`, and the
//! perturbed `strict` runs of [`crate::margin`]. A grasp is accepted when it passes `strict` clean
//! (the hand at most [`sim::protocol::MAX_PENETRATION_MM`] inside the object) and `isaac`, passes the
//! pre-filter's self-penetration bound, and holds in every perturbed run. `strict` goes first because
//! it rejects most attempts (about half of those `isaac` passes), so `isaac` runs only for the few
//! that `strict` keeps.
//!
//! The tests run on every engine of [`AcceptanceConfig::engines`] in turn (Rapier by default; the
//! MuJoCo engine in a build with the `mujoco` feature), each engine only for the grasps every
//! engine before it accepted: a grasp of the set holds in all of them.

use hand::{matrix_to_rot6d, rot6d_to_matrix, HandModel};
use serde::{Deserialize, Serialize};
use sim::{Engine, Evaluator, GraspReport, ObjectModel, Protocol};

use crate::energy::EnergyTerms;
use crate::error::{Result, SynthError};
use crate::margin::{MarginConfig, MarginRecord, MarginTest};

/// Thresholds of the pre-filter, the physics test's push steps and the engines it runs on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AcceptanceConfig {
    /// Deepest hand point inside the object (m), by the energy's SDF grid: a little above the clean
    /// bound, which the evaluator checks exactly.
    pub max_penetration: f64,
    /// Farthest contact from the surface (m).
    pub max_contact_distance: f64,
    /// Largest self-penetration term (m, summed).
    pub max_self_penetration: f64,
    /// Steps per push direction (GAGrasp: 60).
    pub push_steps: usize,
    /// The perturbed `strict` runs a grasp must also pass.
    pub margin: MarginConfig,
    /// The engines every physics test runs on, in order; a grasp must pass on each. Left out of
    /// the configuration's JSON (and so of its fingerprint) when Rapier alone.
    #[serde(default = "rapier_only", skip_serializing_if = "is_rapier_only")]
    pub engines: Vec<Engine>,
}

fn rapier_only() -> Vec<Engine> {
    vec![Engine::Rapier]
}

fn is_rapier_only(engines: &Vec<Engine>) -> bool {
    *engines == rapier_only()
}

impl Default for AcceptanceConfig {
    fn default() -> Self {
        AcceptanceConfig {
            max_penetration: 0.0025,
            max_contact_distance: 0.01,
            max_self_penetration: 0.005,
            push_steps: 60,
            margin: MarginConfig::default(),
            engines: rapier_only(),
        }
    }
}

impl AcceptanceConfig {
    /// The rule in words, from these thresholds (the manifest's `acceptance_rule`).
    pub fn rule(&self) -> String {
        let m = &self.margin;
        let engines: Vec<&str> = self.engines.iter().map(|e| e.name()).collect();
        format!(
            "energy pre-filter: deepest hand point at most {:.1} mm inside the object, every contact \
             within {:.1} mm of its surface, self-penetration at most {:.1} mm; then on each engine \
             of [{}], each test only after the one before passed: strict success with the hand at \
             most {:.1} mm inside (clean), isaac success, and strict success in each of four \
             perturbed runs (root moved {:.1} mm, hand turned {:.1} degrees about the object's \
             centre of mass, joints closed {:.3} rad, load times {:.2}); {} steps per push",
            1e3 * self.max_penetration,
            1e3 * self.max_contact_distance,
            1e3 * self.max_self_penetration,
            engines.join(", "),
            sim::protocol::MAX_PENETRATION_MM,
            1e3 * m.root_shift_m,
            m.root_turn_deg,
            m.joint_shift_rad,
            m.load_factor,
            self.push_steps,
        )
    }
}

/// One physics verdict, compacted from [`GraspReport`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimVerdict {
    pub success: bool,
    /// Success with the hand at most the protocol's clean bound inside the object.
    pub clean: bool,
    /// Largest object displacement over the push directions (m).
    pub max_displacement_m: f64,
    /// Largest object rotation over the push directions (deg).
    pub max_rotation_deg: f64,
    pub penetration_mm: f64,
    pub contacts: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl From<&GraspReport> for SimVerdict {
    fn from(r: &GraspReport) -> Self {
        let max = |v: &[f64; 6]| v.iter().copied().fold(0.0f64, f64::max);
        SimVerdict {
            success: r.success,
            clean: r.clean,
            max_displacement_m: round(max(&r.displacement_m), 1e-6),
            max_rotation_deg: round(max(&r.rotation_deg), 1e-3),
            penetration_mm: round(r.penetration_mm, 1e-3),
            contacts: r.contacts,
            error: r.error.clone(),
        }
    }
}

/// `v` rounded to a multiple of `step` (a power of ten at most 1), as the `f64` nearest that
/// decimal, so that it prints in its short form (`0.17821`, not `0.17820999999999998`).
pub fn round(v: f64, step: f64) -> f64 {
    let per_unit = (1.0 / step).round();
    (v * per_unit).round() / per_unit
}

/// The stored form of a grasp: orthonormal 6D rotation, joints clamped into their limits, every
/// value rounded to 10⁻⁶ (µm, µrad), so that what is evaluated is exactly what is written.
pub fn finalize_grasp(hand: &HandModel, grasp: &[f64]) -> Vec<f64> {
    let r6 = [grasp[3], grasp[4], grasp[5], grasp[6], grasp[7], grasp[8]];
    let r = rot6d_to_matrix(&r6, hand.decoding());
    let mut g = grasp[..3].to_vec();
    g.extend(matrix_to_rot6d(&r));
    let mut q = grasp[9..].to_vec();
    hand.limits().clamp(&mut q);
    g.extend(q);
    g.into_iter().map(|v| round(v, 1e-6)).collect()
}

/// The verdicts of one grasp on one engine, each present when the test before it passed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Judgement {
    pub strict: SimVerdict,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub isaac: Option<SimVerdict>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<MarginRecord>,
}

impl Judgement {
    /// Passes `strict` clean, passes `isaac`, and holds in every perturbed run.
    pub fn accepted(&self) -> bool {
        self.strict.success
            && self.strict.clean
            && self.isaac.as_ref().is_some_and(|s| s.success)
            && self.margin.as_ref().is_some_and(|m| m.held)
    }
}

/// One engine's verdicts, for the engines after the first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EngineJudgement {
    pub engine: Engine,
    #[serde(flatten)]
    pub judgement: Judgement,
}

/// The verdicts of one grasp on the acceptance's engines: the first engine's, then each further
/// engine's while every one before accepted.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdicts {
    pub first: Judgement,
    pub then: Vec<EngineJudgement>,
    /// Engines in the acceptance.
    engines: usize,
}

impl Verdicts {
    /// Accepted on every engine.
    pub fn accepted(&self) -> bool {
        self.then.len() + 1 == self.engines
            && self.first.accepted()
            && self.then.iter().all(|j| j.judgement.accepted())
    }
}

/// The tests on one engine.
struct EngineTests {
    engine: Engine,
    isaac: Evaluator,
    strict: Evaluator,
    margin: MarginTest,
}

impl EngineTests {
    fn new(hand: &HandModel, config: &AcceptanceConfig, engine: Engine) -> Result<Self> {
        let evaluator = |p: Protocol| -> Result<Evaluator> {
            Ok(Evaluator::new(p, config.push_steps, hand.clone())?.on(engine)?)
        };
        Ok(EngineTests {
            engine,
            isaac: evaluator(Protocol::Isaac)?,
            strict: evaluator(Protocol::Strict)?,
            margin: MarginTest::new(hand, config.push_steps, config.margin, engine)?,
        })
    }

    /// The tests in order, each only when the one before passed.
    fn judge(&self, object: &ObjectModel, grasp: &[f64]) -> Judgement {
        let strict = SimVerdict::from(&self.strict.evaluate_one(object, 0, grasp));
        let isaac = (strict.success && strict.clean)
            .then(|| SimVerdict::from(&self.isaac.evaluate_one(object, 0, grasp)));
        let margin = isaac
            .as_ref()
            .is_some_and(|s| s.success)
            .then(|| self.margin.run(&self.strict, object, grasp));
        Judgement {
            strict,
            isaac,
            margin,
        }
    }
}

/// The acceptance test.
pub struct Acceptance {
    pub config: AcceptanceConfig,
    first: EngineTests,
    then: Vec<EngineTests>,
}

impl Acceptance {
    /// Evaluators of both protocols and the perturbed runs for `hand` on each engine of `config`
    /// (an engine this build lacks is an error, as is an empty or repeated list).
    pub fn new(hand: &HandModel, config: AcceptanceConfig) -> Result<Self> {
        let (&first, then) = config.engines.split_first().ok_or_else(|| {
            SynthError::InvalidArgument("the acceptance needs at least one engine".into())
        })?;
        if let Some(e) = config
            .engines
            .iter()
            .enumerate()
            .find_map(|(i, e)| config.engines[..i].contains(e).then_some(e))
        {
            return Err(SynthError::InvalidArgument(format!(
                "engine {e} named twice in the acceptance (first: {first})"
            )));
        }
        let first = EngineTests::new(hand, &config, first)?;
        let then = then
            .iter()
            .map(|&e| EngineTests::new(hand, &config, e))
            .collect::<Result<_>>()?;
        Ok(Acceptance {
            config,
            first,
            then,
        })
    }

    /// Whether the energy terms are good enough to be worth simulating.
    pub fn prefilter(&self, t: &EnergyTerms) -> bool {
        t.total.is_finite()
            && t.max_penetration <= self.config.max_penetration
            && t.max_contact_distance <= self.config.max_contact_distance
            && t.spen <= self.config.max_self_penetration
    }

    /// The tests on each engine in turn, each engine only when the ones before accepted.
    pub fn judge(&self, object: &ObjectModel, grasp: &[f64]) -> Verdicts {
        let first = self.first.judge(object, grasp);
        let mut then = Vec::new();
        let mut go_on = first.accepted();
        for tests in &self.then {
            if !go_on {
                break;
            }
            let judgement = tests.judge(object, grasp);
            go_on = judgement.accepted();
            then.push(EngineJudgement {
                engine: tests.engine,
                judgement,
            });
        }
        Verdicts {
            first,
            then,
            engines: 1 + self.then.len(),
        }
    }
}

/// Near-duplicate thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DedupThresholds {
    /// Root translation (m).
    pub translation: f64,
    /// Root rotation angle (rad).
    pub rotation: f64,
    /// Mean absolute joint difference (rad).
    pub joints: f64,
}

impl Default for DedupThresholds {
    fn default() -> Self {
        DedupThresholds {
            translation: 0.01,
            rotation: 0.1,
            joints: 0.05,
        }
    }
}

/// Whether two grasps are near-duplicates: root translations, root rotations (geodesic angle) and
/// joints (mean absolute difference) all within the thresholds.
pub fn near_duplicate(hand: &HandModel, a: &[f64], b: &[f64], th: &DedupThresholds) -> bool {
    let dt = (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt();
    if dt > th.translation {
        return false;
    }
    let dq = a[9..]
        .iter()
        .zip(&b[9..])
        .map(|(x, y)| (x - y).abs())
        .sum::<f64>()
        / (a.len() - 9).max(1) as f64;
    if dq > th.joints {
        return false;
    }
    let rot = |g: &[f64]| rot6d_to_matrix(&[g[3], g[4], g[5], g[6], g[7], g[8]], hand.decoding());
    let (ra, rb) = (rot(a), rot(b));
    let trace: f64 = (0..3)
        .map(|i| (0..3).map(|k| ra[k][i] * rb[k][i]).sum::<f64>())
        .sum();
    let angle = ((trace - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
    angle <= th.rotation
}

/// Indices of the grasps kept by a greedy pass in order: each is dropped when it is a near-duplicate
/// of an earlier kept one.
pub fn dedup(hand: &HandModel, grasps: &[&[f64]], th: &DedupThresholds) -> Vec<usize> {
    let mut kept: Vec<usize> = Vec::new();
    for (i, g) in grasps.iter().enumerate() {
        if !kept.iter().any(|&k| near_duplicate(hand, grasps[k], g, th)) {
            kept.push(i);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rule_states_the_configured_thresholds_and_engines() {
        let config = AcceptanceConfig {
            max_penetration: 0.003,
            margin: MarginConfig {
                root_shift_m: 0.002,
                load_factor: 1.5,
                ..MarginConfig::default()
            },
            engines: vec![Engine::Rapier, Engine::Mujoco],
            ..AcceptanceConfig::default()
        };
        let rule = config.rule();
        for part in [
            "at most 3.0 mm inside the object",
            "within 10.0 mm",
            "[rapier, mujoco]",
            "at most 2.0 mm inside (clean)",
            "root moved 2.0 mm",
            "turned 1.0 degrees",
            "closed 0.010 rad",
            "load times 1.50",
            "60 steps per push",
        ] {
            assert!(rule.contains(part), "{part:?} missing from {rule:?}");
        }
        assert!(AcceptanceConfig::default().rule().contains("[rapier]"));
    }
}
