//! Post-sampling polish: a generated grasp descends the synthesis energy ([`crate::energy`]) for a
//! few steps, so that a hand the model placed a few millimetres inside the object, or short of it,
//! ends on its surface with the contacts the force-closure term balances.
//!
//! Contacts: for each of the `contacts` slots, the candidate its [`ContactRule`] allows that lies
//! nearest the surface (`min |d(x)|`, each candidate once). Descent: DexGraspNet's annealing
//! ([`Annealer::descend`]) started at the grasp, with a small step (2 mm) and a moderate
//! temperature: a hand sunk into the object comes out by as much as it sank (the palm moves by a
//! few centimetres at most, `tests/polish.rs`), and the set keeps its diversity.
//!
//! Measured on the shipped model's 64 apple grasps (`gagrasp sample` defaults otherwise): clean
//! `strict` success 0.0% -> 60.9%, mean penetration 15.5 mm -> 0.54 mm (docs/results/precision.md).
//!
//! Ranking ([`polish_best`]): the final energy predicts which polished grasps hold (the area
//! under the ROC curve of `E` against clean `strict` success is 0.71-0.81 on nine of the ten
//! test objects, 0.53 on the potted meat can; docs/results/precision.md),
//! so a sampler that draws `oversample` times the grasps asked for and keeps the polished ones
//! of lowest energy returns more that hold, for `oversample` times the sampling and polish time.

use geom::{Mesh, SdfOptions, SignedDistanceField};
use hand::GraspSet;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::accept::finalize_grasp;
use crate::energy::{EnergyWeights, GraspEnergy};
use crate::error::Result;
use crate::field::{
    surface_samples, TrilinearField, DEFAULT_OBJECT_POINTS, DEFAULT_SDF_PADDING,
    DEFAULT_SDF_RESOLUTION,
};
use crate::init::InitialGrasp;
use crate::object_points::ObjectPoints;
use crate::optim::{Annealer, OptResult};
use crate::synth_hand::{ContactRule, SynthHand};

/// The polish's schedule and contacts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PolishConfig {
    pub steps: usize,
    /// Initial RMS-normalised step (m, rad); decays as in [`Annealer::compressed`].
    pub step_size: f64,
    pub start_temperature: f64,
    /// Probability per step and contact of a switch to another allowed candidate.
    pub switch_probability: f64,
    pub contacts: usize,
    pub contact_rule: ContactRule,
    /// The object's SDF grid: cells along its longest side, and margin (m) (the synthesis job's).
    pub sdf_resolution: usize,
    pub sdf_padding: f64,
    /// Object surface samples for the hand-primitive penetration term.
    pub object_points: usize,
    /// Candidates per grasp kept: the sampler draws this many times the grasps asked for, the
    /// polish descends them all and keeps those of lowest final energy ([`polish_best`]); 1
    /// keeps every grasp.
    pub oversample: usize,
}

impl Default for PolishConfig {
    /// 800 steps from a step of 2 mm (2 mrad) at temperature 3: the best of the settings measured
    /// on the shipped model's apple grasps; two grasps drawn per grasp kept: clean `strict`
    /// success on the ten test objects 33.9% -> 51.6% (three: 54.8%) for twice the time
    /// (docs/results/precision.md).
    fn default() -> Self {
        PolishConfig {
            steps: 800,
            step_size: 0.002,
            start_temperature: 3.0,
            switch_probability: 0.1,
            contacts: 4,
            contact_rule: ContactRule::ThumbOpposed,
            sdf_resolution: DEFAULT_SDF_RESOLUTION,
            sdf_padding: DEFAULT_SDF_PADDING,
            object_points: DEFAULT_OBJECT_POINTS,
            oversample: 2,
        }
    }
}

impl PolishConfig {
    /// How many grasps to draw for `n` kept: `n` times [`PolishConfig::oversample`].
    pub fn draws(&self, n: usize) -> usize {
        n.saturating_mul(self.oversample.max(1))
    }
}

/// The object a polish descends against: its SDF and surface samples.
pub struct PolishTarget {
    pub field: TrilinearField,
    pub surface: ObjectPoints,
}

impl PolishTarget {
    /// The target of `mesh`: its SDF on the configured grid and surface samples drawn with a
    /// fixed seed, so that one target serves every polish of the object.
    pub fn new(mesh: &Mesh, config: &PolishConfig) -> Result<Self> {
        let grid = SignedDistanceField::build(
            mesh,
            &SdfOptions {
                resolution: config.sdf_resolution,
                padding: config.sdf_padding,
            },
        )?;
        let surface = ObjectPoints::new(surface_samples(mesh, config.object_points, 0));
        Ok(PolishTarget {
            field: TrilinearField::from_grid(&grid),
            surface,
        })
    }

    /// The synthesis energy of `hand` on this object with term weights `weights`.
    pub fn energy<'a>(&'a self, hand: &'a SynthHand, weights: EnergyWeights) -> GraspEnergy<'a> {
        GraspEnergy {
            hand,
            field: &self.field,
            object_points: &self.surface,
            weights,
        }
    }
}

/// Polishes every grasp of `grasps` ([`polish_all`]) and returns them in the stored form
/// ([`finalize_grasp`]).
pub fn polish_set(
    hand: &SynthHand,
    target: &PolishTarget,
    grasps: &GraspSet,
    config: &PolishConfig,
    seed: u64,
) -> Result<GraspSet> {
    polish_best(hand, target, grasps, config, seed, grasps.len())
}

/// [`polish_set`], keeping the `keep` polished grasps of lowest final energy (every grasp when
/// `keep >= grasps.len()`), in their order in `grasps`; ties go to the earlier grasp.
pub fn polish_best(
    hand: &SynthHand,
    target: &PolishTarget,
    grasps: &GraspSet,
    config: &PolishConfig,
    seed: u64,
    keep: usize,
) -> Result<GraspSet> {
    let polished = polish_all(hand, target, grasps, config, seed)?;
    let mut order: Vec<usize> = (0..polished.len()).collect();
    order.sort_by(|&a, &b| polished[a].terms.total.total_cmp(&polished[b].terms.total));
    order.truncate(keep);
    order.sort_unstable();
    let kept: Vec<Vec<f64>> = order
        .into_iter()
        .map(|i| finalize_grasp(&hand.model, &polished[i].grasp))
        .collect();
    Ok(GraspSet::from_rows(grasps.dof(), &kept)?)
}

/// Every grasp of `grasps` polished in parallel, with its final contacts and energy terms, in
/// the raw form the descent leaves (grasp `i` draws from ChaCha8 stream `i` of `seed`, so the
/// result does not depend on the thread count).
pub fn polish_all(
    hand: &SynthHand,
    target: &PolishTarget,
    grasps: &GraspSet,
    config: &PolishConfig,
    seed: u64,
) -> Result<Vec<OptResult>> {
    let energy = target.energy(hand, EnergyWeights::default());
    let rows: Vec<&[f64]> = grasps.iter().collect();
    rows.par_iter()
        .enumerate()
        .map(|(i, g)| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(i as u64);
            polish(&energy, g, config, &mut rng)
        })
        .collect()
}

/// For each slot, the allowed candidate nearest the object's surface at `grasp` (distinct).
pub fn nearest_contacts(
    energy: &GraspEnergy,
    grasp: &[f64],
    rule: ContactRule,
    count: usize,
) -> Result<Vec<usize>> {
    let poses = energy.hand.model.link_poses(grasp)?;
    let distance = |c: usize| {
        let lp = energy.hand.candidates[c];
        energy.field.distance(poses[lp.link].apply(lp.local)).abs()
    };
    let mut chosen: Vec<usize> = Vec::with_capacity(count);
    for slot in 0..count {
        let best = energy
            .hand
            .pool(rule, slot)
            .iter()
            .copied()
            .filter(|c| !chosen.contains(c))
            .map(|c| (distance(c), c))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, c)) = best {
            chosen.push(c);
        }
    }
    Ok(chosen)
}

/// Polishes one grasp.
pub fn polish(
    energy: &GraspEnergy,
    grasp: &[f64],
    config: &PolishConfig,
    rng: &mut impl Rng,
) -> Result<OptResult> {
    let contacts = nearest_contacts(energy, grasp, config.contact_rule, config.contacts)?;
    let annealer = Annealer {
        start_temperature: config.start_temperature,
        step_size: config.step_size,
        switch_probability: config.switch_probability,
        ..Annealer::compressed(config.steps)
    };
    let start = InitialGrasp {
        grasp: grasp.to_vec(),
        contacts,
    };
    annealer.descend(energy, start, config.contact_rule, rng)
}
