//! Optimisers of the grasp energy.
//!
//! * [`Annealer`]: DexGraspNet's simulated annealing with gradient proposals. At step `s` with step
//!   size `η_s = η₀ γ^⌊s/P_η⌋` and temperature `T_s = T₀ γ^⌊s/P_T⌋`, the proposal is
//!   `g' = g - η_s ∇E / (√v + 10⁻⁶)` with `v ← μ ∇E² + (1 - μ) v` (RMSProp-like, DexGraspNet's `mu`
//!   weighting the new gradient), each contact switched to a random candidate with probability
//!   `p_switch`; it is accepted with probability `min(1, exp((E - E') / T_s))` (Metropolis).
//! * [`AdamOptimizer`]: Adam on `[t, r6, q]` with contacts switched greedily every few steps (a switch
//!   is kept when it lowers `E`) and restarts: at each checkpoint a grasp whose energy is still above
//!   `restart_energy` is replaced by a fresh initial grasp.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::energy::{EnergyTerms, GraspEnergy};
use crate::error::Result;
use crate::init::{InitialGrasp, Initializer};
use crate::synth_hand::{ContactRule, SynthHand};

/// An optimised grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct OptResult {
    pub grasp: Vec<f64>,
    pub contacts: Vec<usize>,
    pub terms: EnergyTerms,
    /// Energy evaluations spent.
    pub evaluations: usize,
    /// Restarts taken (Adam only).
    pub restarts: usize,
}

/// DexGraspNet's annealing schedule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Annealer {
    pub steps: usize,
    pub start_temperature: f64,
    pub decay: f64,
    pub temperature_period: usize,
    pub step_size: f64,
    pub step_period: usize,
    pub mu: f64,
    pub switch_probability: f64,
}

impl Default for Annealer {
    /// DexGraspNet's values, with fewer steps (its 6000 are for a GPU batch).
    fn default() -> Self {
        Annealer {
            steps: 1500,
            start_temperature: 18.0,
            decay: 0.95,
            temperature_period: 30,
            step_size: 0.005,
            step_period: 50,
            mu: 0.98,
            switch_probability: 0.5,
        }
    }
}

/// Each contact, with probability `p`, moved to a random candidate its slot may take.
fn switch_contacts(
    contacts: &[usize],
    p: f64,
    hand: &SynthHand,
    rule: ContactRule,
    rng: &mut impl Rng,
) -> Vec<usize> {
    contacts
        .iter()
        .enumerate()
        .map(|(slot, &c)| {
            if rng.random::<f64>() < p {
                hand.draw_contact(rule, slot, rng)
            } else {
                c
            }
        })
        .collect()
}

impl Annealer {
    /// DexGraspNet's schedule (6000 steps, periods 30 and 50) compressed to `steps` steps: the
    /// periods scale by `steps / 6000`, so the final temperature and step size are DexGraspNet's.
    pub fn compressed(steps: usize) -> Self {
        let scale = |p: usize| ((p * steps) as f64 / 6000.0).round().max(1.0) as usize;
        Annealer {
            steps,
            temperature_period: scale(30),
            step_period: scale(50),
            ..Annealer::default()
        }
    }

    /// Optimises one grasp drawn from `init`.
    pub fn run(
        &self,
        energy: &GraspEnergy,
        init: &Initializer,
        rng: &mut impl Rng,
    ) -> Result<OptResult> {
        self.descend(energy, init.sample(rng), init.config.contact_rule, rng)
    }

    /// Optimises `start`, its contacts switching among the candidates `rule` allows.
    pub fn descend(
        &self,
        energy: &GraspEnergy,
        start: InitialGrasp,
        rule: ContactRule,
        rng: &mut impl Rng,
    ) -> Result<OptResult> {
        let (mut x, mut contacts) = (start.grasp, start.contacts);
        let (mut terms, mut grad) = energy.energy_and_gradient(&x, &contacts)?;
        let mut v = vec![0.0; x.len()];
        for s in 0..self.steps {
            let eta = self.step_size * self.decay.powi((s / self.step_period) as i32);
            let temp =
                self.start_temperature * self.decay.powi((s / self.temperature_period) as i32);
            for (vk, gk) in v.iter_mut().zip(&grad) {
                *vk = self.mu * gk * gk + (1.0 - self.mu) * *vk;
            }
            let proposal: Vec<f64> = x
                .iter()
                .zip(&grad)
                .zip(&v)
                .map(|((xk, gk), vk)| xk - eta * gk / (vk.sqrt() + 1e-6))
                .collect();
            let new_contacts =
                switch_contacts(&contacts, self.switch_probability, energy.hand, rule, rng);
            let Ok((t2, g2)) = energy.energy_and_gradient(&proposal, &new_contacts) else {
                continue;
            };
            let accept = rng.random::<f64>() < ((terms.total - t2.total) / temp).exp();
            if accept {
                x = proposal;
                contacts = new_contacts;
                terms = t2;
                grad = g2;
            }
        }
        Ok(OptResult {
            grasp: x,
            contacts,
            terms,
            evaluations: self.steps + 1,
            restarts: 0,
        })
    }
}

/// Adam with greedy contact switching and restarts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdamOptimizer {
    pub steps: usize,
    pub learning_rate: f64,
    pub beta1: f64,
    pub beta2: f64,
    /// Steps between contact-switch proposals.
    pub switch_period: usize,
    pub switch_probability: f64,
    /// Steps between restart checks.
    pub restart_period: usize,
    /// A grasp above this energy at a check is restarted.
    pub restart_energy: f64,
}

impl Default for AdamOptimizer {
    fn default() -> Self {
        AdamOptimizer {
            steps: 1500,
            learning_rate: 0.003,
            beta1: 0.9,
            beta2: 0.999,
            switch_period: 10,
            switch_probability: 0.25,
            restart_period: 500,
            restart_energy: 3.0,
        }
    }
}

impl AdamOptimizer {
    /// Optimises one grasp drawn from `init` (restarting from fresh draws).
    pub fn run(
        &self,
        energy: &GraspEnergy,
        init: &Initializer,
        rng: &mut impl Rng,
    ) -> Result<OptResult> {
        let start = init.sample(rng);
        let (mut x, mut contacts) = (start.grasp, start.contacts);
        let d = x.len();
        let (mut m, mut v) = (vec![0.0; d], vec![0.0; d]);
        let mut k = 0i32;
        let mut evaluations = 0;
        let mut restarts = 0;
        let mut last = energy.energy(&x, &contacts)?;
        for s in 0..self.steps {
            if s > 0 && s % self.restart_period == 0 && last.total > self.restart_energy {
                let fresh = init.sample(rng);
                x = fresh.grasp;
                contacts = fresh.contacts;
                m.fill(0.0);
                v.fill(0.0);
                k = 0;
                restarts += 1;
            }
            if s > 0 && s % self.switch_period == 0 {
                let proposal = switch_contacts(
                    &contacts,
                    self.switch_probability,
                    energy.hand,
                    init.config.contact_rule,
                    rng,
                );
                evaluations += 1;
                if let Ok(t2) = energy.energy(&x, &proposal) {
                    if t2.total < last.total {
                        contacts = proposal;
                    }
                }
            }
            let (terms, grad) = energy.energy_and_gradient(&x, &contacts)?;
            evaluations += 1;
            last = terms;
            k += 1;
            let (b1, b2) = (self.beta1, self.beta2);
            for j in 0..d {
                m[j] = b1 * m[j] + (1.0 - b1) * grad[j];
                v[j] = b2 * v[j] + (1.0 - b2) * grad[j] * grad[j];
                let mh = m[j] / (1.0 - b1.powi(k));
                let vh = v[j] / (1.0 - b2.powi(k));
                x[j] -= self.learning_rate * mh / (vh.sqrt() + 1e-8);
            }
        }
        let terms = energy.energy(&x, &contacts)?;
        Ok(OptResult {
            grasp: x,
            contacts,
            terms,
            evaluations: evaluations + 1,
            restarts,
        })
    }
}

/// Which optimiser a job uses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Optimizer {
    Anneal(Annealer),
    Adam(AdamOptimizer),
}

impl Optimizer {
    /// Optimises one grasp drawn from `init`.
    pub fn run(
        &self,
        energy: &GraspEnergy,
        init: &Initializer,
        rng: &mut impl Rng,
    ) -> Result<OptResult> {
        match self {
            Optimizer::Anneal(a) => a.run(energy, init, rng),
            Optimizer::Adam(a) => a.run(energy, init, rng),
        }
    }

    /// `anneal` or `adam`.
    pub fn name(&self) -> &'static str {
        match self {
            Optimizer::Anneal(_) => "anneal",
            Optimizer::Adam(_) => "adam",
        }
    }

    /// The optimiser called `name` with its defaults and `steps` steps.
    pub fn parse(name: &str, steps: usize) -> Option<Optimizer> {
        match name {
            "anneal" => Some(Optimizer::Anneal(Annealer::compressed(steps))),
            "adam" => Some(Optimizer::Adam(AdamOptimizer {
                steps,
                restart_period: (steps / 3).max(1),
                ..AdamOptimizer::default()
            })),
            _ => None,
        }
    }
}
