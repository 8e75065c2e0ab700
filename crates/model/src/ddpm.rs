//! `Ddpm`: the forward process and ancestral sampling of Ho et al. 2020 (paper eq. 5-7) on flat
//! per-sample vectors, separate from the network (a DDIM sampler needs only another `step`).
//!
//! * forward (eq. 5): `x_t = sqrt(alpha_bar_t) x_0 + sqrt(1 - alpha_bar_t) eps`;
//! * training (eq. 6): `L = E |eps - eps_theta(x_t, t)|^2`;
//! * reverse (eq. 7): `mu_theta(x_t, t) = (x_t - beta_t / sqrt(1 - alpha_bar_t) eps_theta) / sqrt(alpha_t)`,
//!   `x_{t-1} = mu_hat + sigma_t z`, `z ~ N(0, I)` (none at `t = 0`), with the guided mean
//!   `mu_hat = mu - lambda grad L_phys` ([`crate::sampler`]).

use crate::schedule::NoiseSchedule;
use serde::{Deserialize, Serialize};

/// The reverse-process variance `sigma_t^2`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ReverseVariance {
    /// `beta_tilde_t`, the posterior variance (SceneDiffuser's choice).
    #[default]
    Posterior,
    /// `beta_t`.
    Beta,
}

/// DDPM on a [`NoiseSchedule`].
#[derive(Clone, Debug, PartialEq)]
pub struct Ddpm {
    schedule: NoiseSchedule,
    variance: ReverseVariance,
}

impl Ddpm {
    /// DDPM with the given schedule and reverse variance.
    pub fn new(schedule: NoiseSchedule, variance: ReverseVariance) -> Self {
        Self { schedule, variance }
    }

    /// The schedule.
    pub fn schedule(&self) -> &NoiseSchedule {
        &self.schedule
    }

    /// `T`.
    pub fn steps(&self) -> usize {
        self.schedule.steps()
    }

    /// Eq. 5: `x_t = sqrt(alpha_bar_t) x_0 + sqrt(1 - alpha_bar_t) eps`.
    pub fn q_sample(&self, x0: &[f32], t: usize, eps: &[f32]) -> Vec<f32> {
        let ab = self.schedule.alpha_bar(t);
        let (a, b) = (ab.sqrt(), (1.0 - ab).sqrt());
        x0.iter()
            .zip(eps)
            .map(|(&x, &e)| (a * x as f64 + b * e as f64) as f32)
            .collect()
    }

    /// `x_0` implied by `x_t` and a noise estimate: `(x_t - sqrt(1 - alpha_bar_t) eps) / sqrt(alpha_bar_t)`.
    pub fn predict_x0(&self, xt: &[f32], t: usize, eps: &[f32]) -> Vec<f32> {
        let ab = self.schedule.alpha_bar(t);
        xt.iter()
            .zip(eps)
            .map(|(&x, &e)| ((x as f64 - (1.0 - ab).sqrt() * e as f64) / ab.sqrt()) as f32)
            .collect()
    }

    /// Eq. 7's mean: `mu = (x_t - beta_t / sqrt(1 - alpha_bar_t) eps) / sqrt(alpha_t)`.
    pub fn posterior_mean(&self, xt: &[f32], t: usize, eps: &[f32]) -> Vec<f32> {
        let s = &self.schedule;
        let k = s.beta(t) / (1.0 - s.alpha_bar(t)).sqrt();
        let a = s.alpha(t).sqrt();
        xt.iter()
            .zip(eps)
            .map(|(&x, &e)| ((x as f64 - k * e as f64) / a) as f32)
            .collect()
    }

    /// `sigma_t^2` of the reverse step from `t` (0 at `t = 0`: the last step adds no noise).
    pub fn reverse_variance(&self, t: usize) -> f64 {
        if t == 0 {
            return 0.0;
        }
        match self.variance {
            ReverseVariance::Posterior => self.schedule.posterior_variance(t),
            ReverseVariance::Beta => self.schedule.beta(t),
        }
    }

    /// One ancestral step: `x_{t-1} = mu_hat + sigma_t z`, given the (possibly guided) mean.
    pub fn step_from_mean(&self, mean: &[f32], t: usize, z: &[f32]) -> Vec<f32> {
        let sigma = self.reverse_variance(t).sqrt();
        mean.iter()
            .zip(z)
            .map(|(&m, &z)| (m as f64 + sigma * z as f64) as f32)
            .collect()
    }
}
