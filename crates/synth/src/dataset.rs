//! The dataset a job's chunks add up to: `shadowhand.pt` (MultiDex layout), `grasps.json` (the
//! project's grasp file, compact) and `manifest.json` (seed, version, configuration, per-object and
//! per-grasp energies and evaluation results), all written atomically.

use std::path::{Path, PathBuf};

use hand::io::{multidex_file, GraspFile};
use hand::GraspSet;
use serde::{Deserialize, Serialize};

use crate::error::{Result, SynthError};
use crate::job::{JobConfig, ObjectProgress, FORMAT_VERSION};

/// One object's line of the manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectEntry {
    pub name: String,
    pub split: String,
    pub target: usize,
    pub complete: bool,
    pub chunks: usize,
    pub attempts: usize,
    pub prefiltered: usize,
    pub isaac_passed: usize,
    pub strict_passed: usize,
    pub strict_clean: usize,
    /// Attempts that passed every test (before de-duplication).
    pub accepted: usize,
    /// Attempts started from a kept grasp ([`crate::neighbours`]), and how many of them passed
    /// every test.
    pub neighbour_attempts: usize,
    pub neighbour_accepted: usize,
    /// Kept grasps found from the initial distribution: the roots of the lineages the kept
    /// neighbours descend from.
    pub lineages: usize,
    pub unique: usize,
    pub kept: usize,
    pub cpu_seconds: f64,
    pub wall_seconds: f64,
    /// CPU seconds per kept grasp.
    pub cpu_seconds_per_grasp: Option<f64>,
    /// Share of kept grasps that also pass `strict`.
    pub strict_success_rate: Option<f64>,
    /// Stopped under the give-up yield (see [`NotHoldable`]).
    pub not_holdable: bool,
    /// Mean per-joint standard deviation of the kept grasps (rad), GenDexGrasp's diversity.
    pub diversity_rad: Option<f64>,
}

/// One grasp's line of the manifest (index into `grasps.json` / `shadowhand.pt`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspEntry {
    pub object: String,
    pub chunk: usize,
    pub attempt: usize,
    /// The kept grasp of the same object its attempt started from (its position in the object's
    /// kept grasps, in this file's order); `None`: from the initial distribution.
    pub parent: Option<usize>,
    pub energy: f64,
    pub e_fc: f64,
    pub e_dis: f64,
    pub e_pen: f64,
    pub isaac_displacement_m: Option<f64>,
    pub strict_success: bool,
    pub strict_clean: bool,
    pub strict_displacement_m: Option<f64>,
    pub strict_penetration_mm: Option<f64>,
    /// Largest displacement over the perturbed `strict` runs (m; the limit is 0.02).
    pub margin_worst_displacement_m: Option<f64>,
}

/// An object the hand could not hold under `strict` with margin: its share of accepted attempts
/// stayed under the job's give-up yield after its give-up attempts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NotHoldable {
    pub name: String,
    pub attempts: usize,
    pub accepted: usize,
    /// Bounding-box extent of the mesh (m).
    pub extent_m: [f64; 3],
    /// Mass of the mesh's volume at the `strict` density (kg).
    pub strict_mass_kg: f64,
}

/// Totals over the objects.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Totals {
    pub objects: usize,
    pub complete_objects: usize,
    pub grasps: usize,
    pub attempts: usize,
    pub isaac_passed: usize,
    pub strict_passed: usize,
    pub strict_clean: usize,
    pub accepted: usize,
    pub neighbour_attempts: usize,
    pub neighbour_accepted: usize,
    pub cpu_seconds: f64,
    pub wall_seconds: f64,
    /// Kept grasps per CPU hour.
    pub accepted_per_cpu_hour: Option<f64>,
    /// CPU seconds per kept grasp (the budget is 2).
    pub cpu_seconds_per_grasp: Option<f64>,
    /// Share of attempts accepted (before de-duplication).
    pub acceptance_rate: Option<f64>,
    /// Share of attempts that pass `strict` (before de-duplication).
    pub strict_pass_rate: Option<f64>,
    pub strict_success_rate: Option<f64>,
    /// Diversity over all kept grasps, and the mean of the per-object values.
    pub diversity_rad: Option<f64>,
    pub mean_object_diversity_rad: Option<f64>,
}

/// `manifest.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub format: u32,
    pub crate_version: String,
    pub command: String,
    pub seed: u64,
    pub fingerprint: String,
    pub config: JobConfig,
    /// What a grasp must pass to enter the set ([`crate::accept::AcceptanceConfig::rule`]).
    #[serde(default)]
    pub acceptance_rule: String,
    pub totals: Totals,
    pub objects: Vec<ObjectEntry>,
    /// Objects listed as not holdable by this hand under `strict` with margin.
    pub not_holdable: Vec<NotHoldable>,
    pub grasps: Vec<GraspEntry>,
    /// Objects of the split left out (e.g. missing meshes with `--skip-missing`), with the reason.
    pub skipped: Vec<(String, String)>,
}

fn ratio(a: usize, b: usize) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

/// Builds the manifest and writes the three files under `out`; returns their paths and the manifest.
pub fn write_dataset(
    hand: &hand::HandModel,
    config: &JobConfig,
    progress: &[ObjectProgress],
    skipped: Vec<(String, String)>,
    command: &str,
    out: &Path,
) -> Result<(Manifest, Vec<PathBuf>)> {
    let mut grasps = GraspSet::new(hand.dof());
    let mut names = Vec::new();
    let mut entries = Vec::new();
    let mut objects = Vec::new();
    let mut not_holdable = Vec::new();
    for p in progress {
        if p.not_holdable {
            not_holdable.push(not_holdable_entry(p)?);
        }
        let kept: Vec<(&[f64], &crate::job::AttemptRecord, usize)> = p
            .kept
            .iter()
            .filter_map(|(c, a)| a.grasp.as_deref().map(|g| (g, a, *c)))
            .collect();
        let strict_ok = kept
            .iter()
            .filter(|(_, a, _)| a.strict.as_ref().is_some_and(|s| s.success))
            .count();
        let joints: Vec<&[f64]> = kept.iter().map(|(g, _, _)| &g[9..]).collect();
        objects.push(ObjectEntry {
            name: p.task.name.clone(),
            split: p.task.split.clone(),
            target: p.task.target,
            complete: p.complete,
            chunks: p.chunks,
            attempts: p.attempts,
            prefiltered: p.prefiltered,
            isaac_passed: p.isaac_passed,
            strict_passed: p.strict_passed,
            strict_clean: p.strict_clean,
            accepted: p.accepted,
            neighbour_attempts: p.neighbour_attempts,
            neighbour_accepted: p.neighbour_accepted,
            lineages: kept.iter().filter(|(_, a, _)| a.parent.is_none()).count(),
            unique: p.unique,
            kept: kept.len(),
            cpu_seconds: p.cpu_seconds,
            wall_seconds: p.wall_seconds,
            cpu_seconds_per_grasp: (!kept.is_empty()).then(|| p.cpu_seconds / kept.len() as f64),
            strict_success_rate: ratio(strict_ok, kept.len()),
            not_holdable: p.not_holdable,
            diversity_rad: sim::metrics::diversity(&joints),
        });
        for (g, a, c) in kept {
            grasps.push(g)?;
            names.push(p.task.name.clone());
            let strict = a.strict.as_ref();
            entries.push(GraspEntry {
                object: p.task.name.clone(),
                chunk: c,
                attempt: a.attempt,
                parent: a.parent,
                energy: a.energy.total,
                e_fc: a.energy.fc,
                e_dis: a.energy.dis,
                e_pen: a.energy.pen,
                isaac_displacement_m: a.isaac.as_ref().map(|v| v.max_displacement_m),
                strict_success: strict.is_some_and(|s| s.success),
                strict_clean: strict.is_some_and(|s| s.success && s.clean),
                strict_displacement_m: strict.map(|v| v.max_displacement_m),
                strict_penetration_mm: strict.map(|v| v.penetration_mm),
                margin_worst_displacement_m: a.margin.as_ref().map(|m| m.worst_displacement_m),
            });
        }
    }
    let cpu: f64 = objects.iter().map(|o| o.cpu_seconds).sum();
    let attempts: usize = objects.iter().map(|o| o.attempts).sum();
    let isaac_passed: usize = objects.iter().map(|o| o.isaac_passed).sum();
    let accepted: usize = objects.iter().map(|o| o.accepted).sum();
    let strict_passed: usize = objects.iter().map(|o| o.strict_passed).sum();
    let all_joints: Vec<&[f64]> = grasps.iter().map(|g| &g[9..]).collect();
    let divs: Vec<f64> = objects.iter().filter_map(|o| o.diversity_rad).collect();
    let totals = Totals {
        objects: objects.len(),
        complete_objects: objects.iter().filter(|o| o.complete).count(),
        grasps: grasps.len(),
        attempts,
        isaac_passed,
        strict_passed,
        strict_clean: objects.iter().map(|o| o.strict_clean).sum(),
        accepted,
        neighbour_attempts: objects.iter().map(|o| o.neighbour_attempts).sum(),
        neighbour_accepted: objects.iter().map(|o| o.neighbour_accepted).sum(),
        cpu_seconds: cpu,
        wall_seconds: objects.iter().map(|o| o.wall_seconds).sum(),
        accepted_per_cpu_hour: (cpu > 0.0).then(|| grasps.len() as f64 / cpu * 3600.0),
        cpu_seconds_per_grasp: (!grasps.is_empty()).then(|| cpu / grasps.len() as f64),
        acceptance_rate: ratio(accepted, attempts),
        strict_pass_rate: ratio(strict_passed, attempts),
        strict_success_rate: ratio(
            entries.iter().filter(|e| e.strict_success).count(),
            entries.len(),
        ),
        diversity_rad: sim::metrics::diversity(&all_joints),
        mean_object_diversity_rad: sim::metrics::mean(divs),
    };
    let manifest = Manifest {
        format: FORMAT_VERSION,
        crate_version: env!("CARGO_PKG_VERSION").into(),
        command: command.into(),
        seed: config.seed,
        fingerprint: config.fingerprint(),
        config: config.clone(),
        acceptance_rule: config.acceptance.rule(),
        totals,
        objects,
        not_holdable,
        grasps: entries,
        skipped,
    };
    let pt = out.join("shadowhand.pt");
    multidex_file(hand, &grasps, &names).write(&pt)?;
    let json = out.join("grasps.json");
    let file = GraspFile::new(hand, &grasps, names);
    write_json(&json, &file)?;
    let man = out.join("manifest.json");
    write_json(&man, &manifest)?;
    Ok((manifest, vec![pt, json, man]))
}

fn not_holdable_entry(p: &ObjectProgress) -> Result<NotHoldable> {
    let mesh = geom::load_mesh(&p.task.mesh)?;
    Ok(NotHoldable {
        name: p.task.name.clone(),
        attempts: p.attempts,
        accepted: p.accepted,
        extent_m: mesh.bounds().extent(),
        strict_mass_kg: sim::Protocol::Strict
            .params(sim::protocol::PUSH_STEPS)
            .object_density
            * mesh.volume().abs(),
    })
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string(value).map_err(|e| SynthError::io(path, "serialise", e))?;
    geom::write_atomic(path, text.as_bytes())?;
    Ok(())
}
