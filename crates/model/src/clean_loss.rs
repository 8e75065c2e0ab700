//! `CleanGraspLoss`: a physics loss on the network's predicted clean grasp, added to the epsilon
//! objective so that the model learns hands that touch the object instead of sinking into it (the
//! kind of term DexDiffuser, UGG and DexGrasp Anything train with).
//!
//! For a noisy grasp `x_t` and the prediction `eps_theta`, the clean estimate is
//! `x0_hat = (x_t - sqrt(1 - abar_t) eps_theta) / sqrt(abar_t)` (Ho et al. 2020, eq. 15),
//! denormalised to `g_hat` in the object frame ([`GraspNormaliser::denormalise_centred`] plus the
//! centroid). Over an update's `B` grasps
//!
//! `L_clean = lambda / B * sum_i abar_{t_i} E(g_hat_i)`,
//!
//! `E` the synthesis energy ([`synth::energy`]) with the weights of [`CleanLossConfig::energy`]
//! (by default DexGraspNet's contact distance, penetration, self-penetration and joint-limit
//! terms, without force closure), its contacts the pads nearest the surface at `g_hat` (the
//! polish's thumb-opposed rule, [`synth::polish::nearest_contacts`]). The weight `abar_t` counts the
//! low-noise steps, where `x0_hat` is one grasp, above the noisy ones, where it is a blur of many.
//!
//! The energy and its gradient are computed outside the autograd graph (f64, hand-written
//! gradient); the chain rule through `x0_hat` and the denormalisation gives the cotangent
//! `c_i = dL_clean / d eps_theta_i = -lambda / B * abar_t sqrt((1 - abar_t) / abar_t)
//! (dg/dx)^T dE/dg`, which the trainer adds to the graph as `sum <c, eps_theta - stop(eps_theta)>`
//! (value 0, gradient `c`). A clean estimate whose energy is not finite (a noisy 6D rotation
//! with collinear columns) contributes nothing and is counted.

use crate::ddpm::Ddpm;
use crate::error::{ModelError, Result};
use crate::normalise::GraspNormaliser;
use hand::HandModel;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use synth::polish::nearest_contacts;
use synth::{EnergyWeights, GraspEnergy, PolishConfig, PolishTarget, SynthHand};

/// The clean-grasp loss's settings (saved with the training configuration).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CleanLossConfig {
    /// `lambda`, the loss's weight against the epsilon objective.
    pub weight: f64,
    /// The energy's term weights.
    pub energy: EnergyWeights,
}

impl CleanLossConfig {
    /// Weight `lambda` on DexGraspNet's energy without its force-closure term (contact distance
    /// 100, penetration 100, self-penetration 10, joint limits 1).
    pub fn new(weight: f64) -> Self {
        CleanLossConfig {
            weight,
            energy: EnergyWeights {
                fc: 0.0,
                ..EnergyWeights::default()
            },
        }
    }

    /// Refuses a weight that is not positive and finite.
    pub fn validate(&self) -> Result<()> {
        if !(self.weight > 0.0 && self.weight.is_finite()) {
            return Err(ModelError::config(
                "clean-grasp loss",
                format!("weight {} must be positive and finite", self.weight),
            ));
        }
        Ok(())
    }
}

/// One object's part of an update: the noisy grasps, their steps and the network's noise
/// estimates (flat `[B * d]`, normalised), in f64.
pub struct CleanLossInput<'a> {
    /// Index of the object among the loss's targets (the dataset's object order).
    pub object: usize,
    pub centroid: [f64; 3],
    pub xt: &'a [f64],
    pub t: &'a [usize],
    pub eps: &'a [f64],
    /// `B`, the update's number of grasps over all its objects.
    pub batch_grasps: usize,
}

/// What the loss found on one object's grasps.
#[derive(Clone, Debug, PartialEq)]
pub struct CleanLossTerms {
    /// `L_clean`'s share of these grasps.
    pub loss: f64,
    /// `dL_clean / d eps_theta`, flat like the input.
    pub cotangent: Vec<f64>,
    /// Sum over the grasps of `E(g_hat)` (unweighted by `abar_t` and `lambda`).
    pub energy_sum: f64,
    /// Sum over the grasps of the deepest hand point inside the object at `g_hat` (m).
    pub penetration_sum: f64,
    /// Grasps whose clean estimate gave a finite energy.
    pub evaluated: usize,
    /// Grasps left out for a non-finite energy.
    pub skipped: usize,
}

/// The loss on a dataset's objects: the hand's synthesis model and each object's SDF and
/// surface samples (the polish's grid).
pub struct CleanGraspLoss {
    config: CleanLossConfig,
    hand: SynthHand,
    targets: Vec<PolishTarget>,
    /// The polish's grid and contact rule, which the loss shares.
    polish: PolishConfig,
}

impl CleanGraspLoss {
    /// The loss for `hand` on `meshes` (one per dataset object, in its order); the SDFs are
    /// built in parallel.
    pub fn new(config: CleanLossConfig, hand: &HandModel, meshes: &[geom::Mesh]) -> Result<Self> {
        config.validate()?;
        let grid = PolishConfig::default();
        let targets = meshes
            .par_iter()
            .map(|m| PolishTarget::new(m, &grid))
            .collect::<std::result::Result<Vec<_>, _>>()?;
        Ok(CleanGraspLoss {
            config,
            hand: SynthHand::new(hand.clone())?,
            targets,
            polish: grid,
        })
    }

    /// The settings.
    pub fn config(&self) -> &CleanLossConfig {
        &self.config
    }

    /// Number of objects it holds targets for.
    pub fn objects(&self) -> usize {
        self.targets.len()
    }

    /// The loss, its cotangent and its diagnostics on one object's grasps.
    pub fn terms(
        &self,
        input: &CleanLossInput,
        normaliser: &GraspNormaliser,
        ddpm: &Ddpm,
    ) -> Result<CleanLossTerms> {
        let energy = self.energy(input.object)?;
        let d = normaliser.joints() + 9;
        if input.xt.len() != input.t.len() * d || input.eps.len() != input.xt.len() {
            return Err(ModelError::shape(
                "clean-grasp loss input",
                format!("{} grasps of {d} floats", input.t.len()),
                format!("x_t {} and eps {} floats", input.xt.len(), input.eps.len()),
            ));
        }
        let scale = self.config.weight / input.batch_grasps.max(1) as f64;
        let mut out = CleanLossTerms {
            loss: 0.0,
            cotangent: vec![0.0; input.xt.len()],
            energy_sum: 0.0,
            penetration_sum: 0.0,
            evaluated: 0,
            skipped: 0,
        };
        for (i, &t) in input.t.iter().enumerate() {
            let ab = ddpm.schedule().alpha_bar(t);
            let k = ((1.0 - ab) / ab).sqrt();
            let row = i * d..(i + 1) * d;
            let x0: Vec<f64> = input.xt[row.clone()]
                .iter()
                .zip(&input.eps[row.clone()])
                .map(|(&x, &e)| x / ab.sqrt() - k * e)
                .collect();
            let mut g = normaliser.denormalise_centred(&x0);
            for (v, c) in g.iter_mut().zip(input.centroid) {
                *v += c;
            }
            let Some((terms, grad)) = self.energy_at(&energy, &g, true) else {
                out.skipped += 1;
                continue;
            };
            let dx0 = normaliser.pullback(&x0, &grad);
            let w = scale * ab;
            out.loss += w * terms.total;
            for (c, v) in out.cotangent[row].iter_mut().zip(dx0) {
                *c = -w * k * v;
            }
            out.energy_sum += terms.total;
            out.penetration_sum += terms.max_penetration;
            out.evaluated += 1;
        }
        Ok(out)
    }

    /// The energy's terms at grasp `g` (object frame) on object `object`, as the loss sees it;
    /// `None` when they are not finite.
    pub fn energy_terms(&self, object: usize, g: &[f64]) -> Result<Option<synth::EnergyTerms>> {
        let energy = self.energy(object)?;
        Ok(self.energy_at(&energy, g, false).map(|(terms, _)| terms))
    }

    /// The energy on object `object`.
    fn energy(&self, object: usize) -> Result<GraspEnergy<'_>> {
        let target = self.targets.get(object).ok_or_else(|| {
            ModelError::config(
                "clean-grasp loss",
                format!("object {object} of {} targets", self.targets.len()),
            )
        })?;
        Ok(target.energy(&self.hand, self.config.energy))
    }

    /// The energy (and with `want_grad` its gradient) at `g`, `None` when not finite.
    fn energy_at(
        &self,
        energy: &GraspEnergy,
        g: &[f64],
        want_grad: bool,
    ) -> Option<(synth::EnergyTerms, Vec<f64>)> {
        let rule = self.polish.contact_rule;
        let contacts = nearest_contacts(energy, g, rule, self.polish.contacts).ok()?;
        let (terms, grad) = if want_grad {
            energy.energy_and_gradient(g, &contacts).ok()?
        } else {
            (energy.energy(g, &contacts).ok()?, Vec::new())
        };
        (terms.total.is_finite() && grad.iter().all(|v| v.is_finite())).then_some((terms, grad))
    }
}
