//! The evaluation report: per grasp, per object and overall, serialisable to JSON.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::metrics::{diversity, mean};
use crate::physics::Engine;
use crate::protocol::{Protocol, ProtocolParams};
use crate::trial::SettleMotion;

/// The outcome for one grasp. A grasp that could not be evaluated has `error` set and counts as a failure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspReport {
    pub object: String,
    /// Position of the grasp in its file.
    pub index: usize,
    pub success: bool,
    /// Succeeded with the hand at most the report's `max_penetration_mm` inside the object.
    pub clean: bool,
    /// Displacement per direction (+x, -x, +y, -y, +z, -z), m. The test stops at the first direction
    /// that fails, so the later ones are NaN, written `null` in the JSON (as all six are for a
    /// grasp that could not be evaluated).
    #[serde(deserialize_with = "nan_for_null")]
    pub displacement_m: [f64; 6],
    /// Rotation per direction, degrees (NaN / `null` where not run).
    #[serde(deserialize_with = "nan_for_null")]
    pub rotation_deg: [f64; 6],
    /// Directions run (6 unless one failed early; 0 for a grasp that could not be evaluated).
    pub pushes_run: usize,
    /// How far the object moved in the hand while the fingers closed, before the loads (`None`
    /// for a grasp that could not be evaluated).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub settle: Option<SettleMotion>,
    /// Deepest hand surface point inside the object, mm.
    pub penetration_mm: f64,
    /// Links within 5 mm of the object.
    pub contacts: usize,
    /// The grasp's joint vector (for diversity; empty when the grasp was rejected).
    #[serde(skip)]
    pub joints: Vec<f64>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub error: Option<String>,
}

impl GraspReport {
    /// The row of a grasp that could not be evaluated.
    pub fn failed(object: &str, index: usize, error: String) -> Self {
        GraspReport {
            object: object.to_string(),
            index,
            success: false,
            clean: false,
            displacement_m: [f64::NAN; 6],
            rotation_deg: [f64::NAN; 6],
            pushes_run: 0,
            settle: None,
            penetration_mm: f64::NAN,
            contacts: 0,
            joints: Vec::new(),
            error: Some(error),
        }
    }
}

/// Reads six numbers where `null` (a push that was not run) is NaN, the inverse of how serde_json
/// writes NaN.
fn nan_for_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 6], D::Error> {
    let values = <[Option<f64>; 6]>::deserialize(d)?;
    Ok(values.map(|v| v.unwrap_or(f64::NAN)))
}

/// Aggregates over one object's grasps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectSummary {
    /// Grasps in the file for this object.
    pub n: usize,
    /// Of which could not be evaluated.
    pub errors: usize,
    pub success_rate: f64,
    /// Share of grasps that succeed with the hand at most `max_penetration_mm` inside the object.
    pub clean_success_rate: f64,
    /// Diversity over every evaluated grasp (rad).
    pub diversity_rad: Option<f64>,
    /// Diversity over the successful grasps (rad).
    pub diversity_success_rad: Option<f64>,
    /// Mean penetration over evaluated grasps (mm).
    pub penetration_mm: Option<f64>,
    /// Mean contact count over evaluated grasps.
    pub contacts: Option<f64>,
}

impl ObjectSummary {
    fn of(grasps: &[&GraspReport]) -> Self {
        let ok: Vec<&GraspReport> = grasps
            .iter()
            .copied()
            .filter(|g| g.error.is_none())
            .collect();
        let all: Vec<&[f64]> = ok.iter().map(|g| g.joints.as_slice()).collect();
        let good: Vec<&[f64]> = ok
            .iter()
            .filter(|g| g.success)
            .map(|g| g.joints.as_slice())
            .collect();
        ObjectSummary {
            n: grasps.len(),
            errors: grasps.len() - ok.len(),
            success_rate: share(grasps, |g| g.success),
            clean_success_rate: share(grasps, |g| g.clean),
            diversity_rad: diversity(&all),
            diversity_success_rad: diversity(&good),
            penetration_mm: mean(ok.iter().map(|g| g.penetration_mm)),
            contacts: mean(ok.iter().map(|g| g.contacts as f64)),
        }
    }
}

/// The share of `grasps` for which `pass` holds (0 for none).
fn share(grasps: &[&GraspReport], pass: impl Fn(&GraspReport) -> bool) -> f64 {
    grasps.iter().filter(|g| pass(g)).count() as f64 / grasps.len().max(1) as f64
}

/// How many per-grasp errors [`EvalReport::error_summary`] spells out.
pub const SHOWN_ERRORS: usize = 3;

/// The whole evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    pub protocol: Protocol,
    /// The physics engine that stepped the test (reports written before there were two name
    /// none: Rapier).
    #[serde(default)]
    pub engine: Engine,
    /// Steps per push direction.
    pub steps: usize,
    /// Grasps in the input.
    pub n: usize,
    /// Penetration bound (mm) of the clean verdict.
    pub max_penetration_mm: f64,
    /// Mean over objects of the per-object success rate.
    pub success_rate: f64,
    /// Mean over objects of the per-object clean success rate (the headline).
    pub clean_success_rate: f64,
    /// Diversity over every evaluated grasp (rad).
    pub diversity_rad: Option<f64>,
    /// Diversity over the successful grasps (rad).
    pub diversity_success_rad: Option<f64>,
    /// Mean penetration over evaluated grasps (mm).
    pub penetration_mm: Option<f64>,
    /// Mean contact count over evaluated grasps.
    pub contacts: Option<f64>,
    /// Grasps that could not be evaluated.
    pub errors: usize,
    pub per_object: BTreeMap<String, ObjectSummary>,
    pub per_grasp: Vec<GraspReport>,
}

impl EvalReport {
    /// Aggregates per-grasp results.
    pub fn new(params: &ProtocolParams, engine: Engine, per_grasp: Vec<GraspReport>) -> Self {
        let mut by_object: BTreeMap<String, Vec<&GraspReport>> = BTreeMap::new();
        for g in &per_grasp {
            by_object.entry(g.object.clone()).or_default().push(g);
        }
        let per_object: BTreeMap<String, ObjectSummary> = by_object
            .iter()
            .map(|(k, v)| (k.clone(), ObjectSummary::of(v)))
            .collect();
        let all: Vec<&GraspReport> = per_grasp.iter().collect();
        let overall = ObjectSummary::of(&all);
        EvalReport {
            protocol: params.protocol,
            engine,
            steps: params.push_steps,
            n: per_grasp.len(),
            max_penetration_mm: params.max_penetration_mm,
            success_rate: mean(per_object.values().map(|o| o.success_rate)).unwrap_or(0.0),
            clean_success_rate: mean(per_object.values().map(|o| o.clean_success_rate))
                .unwrap_or(0.0),
            diversity_rad: overall.diversity_rad,
            diversity_success_rad: overall.diversity_success_rad,
            penetration_mm: overall.penetration_mm,
            contacts: overall.contacts,
            errors: overall.errors,
            per_object,
            per_grasp,
        }
    }

    /// `None` when every grasp was evaluated; otherwise how many were not and the first
    /// [`SHOWN_ERRORS`] reasons.
    pub fn error_summary(&self) -> Option<String> {
        let failed: Vec<String> = self
            .per_grasp
            .iter()
            .filter_map(|g| {
                g.error
                    .as_ref()
                    .map(|e| format!("{} #{}: {e}", g.object, g.index))
            })
            .collect();
        (!failed.is_empty()).then(|| {
            let more = failed.len().saturating_sub(SHOWN_ERRORS);
            format!(
                "{} of {} grasps could not be evaluated: {}{}",
                failed.len(),
                self.n,
                failed[..failed.len().min(SHOWN_ERRORS)].join("; "),
                if more > 0 {
                    format!("; and {more} more")
                } else {
                    String::new()
                }
            )
        })
    }

    /// The report as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// A plain-text table: one row per object, then the overall row.
    pub fn table(&self) -> String {
        let f = |v: Option<f64>, p: usize| v.map_or("-".to_string(), |x| format!("{x:.p$}"));
        let mut out = format!(
            "protocol {} ({} steps per direction, engine {}), {} grasps, {} errors; clean = success with at most {} mm penetration\n{:<32} {:>6} {:>8} {:>8} {:>9} {:>9} {:>9} {:>8}\n",
            self.protocol.name(),
            self.steps,
            self.engine.name(),
            self.n,
            self.errors,
            self.max_penetration_mm,
            "object",
            "n",
            "clean",
            "success",
            "div(all)",
            "div(succ)",
            "pen(mm)",
            "contacts"
        );
        for (name, o) in &self.per_object {
            out += &format!(
                "{:<32} {:>6} {:>7.1}% {:>7.1}% {:>9} {:>9} {:>9} {:>8}\n",
                name,
                o.n,
                100.0 * o.clean_success_rate,
                100.0 * o.success_rate,
                f(o.diversity_rad, 3),
                f(o.diversity_success_rad, 3),
                f(o.penetration_mm, 2),
                f(o.contacts, 1)
            );
        }
        out += &format!(
            "{:<32} {:>6} {:>7.1}% {:>7.1}% {:>9} {:>9} {:>9} {:>8}\n",
            "overall (mean over objects)",
            self.n,
            100.0 * self.clean_success_rate,
            100.0 * self.success_rate,
            f(self.diversity_rad, 3),
            f(self.diversity_success_rad, 3),
            f(self.penetration_mm, 2),
            f(self.contacts, 1)
        );
        out
    }
}
