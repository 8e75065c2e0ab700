//! `Ddpm`: the forward process and ancestral sampling of Ho et al. 2020 (paper eq. 5-7) on flat
//! per-sample vectors, separate from the network, and the DDIM sampler on the same schedule.
//!
//! * forward (eq. 5): `x_t = sqrt(alpha_bar_t) x_0 + sqrt(1 - alpha_bar_t) eps`;
//! * training (eq. 6): `L = E |eps - eps_theta(x_t, t)|^2`;
//! * reverse (eq. 7): `mu_theta(x_t, t) = (x_t - beta_t / sqrt(1 - alpha_bar_t) eps_theta) / sqrt(alpha_t)`,
//!   `x_{t-1} = mu_hat + sigma_t z`, `z ~ N(0, I)` (none at `t = 0`), with the guided mean
//!   `mu_hat = mu - lambda grad L_phys` ([`crate::sampler`]).

use crate::error::{ModelError, Result};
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

/// How the reverse process walks from `x_T` to `x_0`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum SamplingMethod {
    /// Eq. 7 on every one of the `T` steps.
    #[default]
    Ancestral,
    /// DDIM (Song, Meng & Ermon 2021, eq. 12) on `steps` quadratically spaced timesteps
    /// ([`quadratic_timesteps`]) of the same trained network: with `x0_hat = (x_t - sqrt(1 - abar_t) eps) / sqrt(abar_t)`,
    /// `x_s = sqrt(abar_s) x0_hat + sqrt(1 - abar_s - sigma^2) eps + sigma z`,
    /// `sigma = eta sqrt((1 - abar_s) / (1 - abar_t)) sqrt(1 - abar_t / abar_s)` for the next
    /// timestep `s < t` (`abar_{-1} = 1`). `eta = 0` is deterministic; `eta = 1` on all `T`
    /// steps is the ancestral sampler with the posterior variance.
    Ddim { steps: usize, eta: f64 },
}

/// One reverse step: its deterministic part (the mean that guidance moves) and the standard
/// deviation of the noise added to it.
#[derive(Clone, Debug, PartialEq)]
pub struct ReverseStep {
    pub mean: Vec<f32>,
    pub sigma: f64,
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

    /// The timesteps a sampler visits, from `T - 1` down to 0: all of them for the ancestral
    /// sampler, `steps` of them on a quadratic spacing for DDIM ([`quadratic_timesteps`]).
    pub fn timesteps(&self, method: SamplingMethod) -> Result<Vec<usize>> {
        let big_t = self.steps();
        match method {
            SamplingMethod::Ancestral => Ok((0..big_t).rev().collect()),
            SamplingMethod::Ddim { steps, eta } => {
                if steps == 0 || steps > big_t {
                    return Err(ModelError::config(
                        "DDIM",
                        format!("steps must be in 1..={big_t} (the trained T), got {steps}"),
                    ));
                }
                if !(0.0..=1.0).contains(&eta) {
                    return Err(ModelError::config(
                        "DDIM",
                        format!("eta must be in [0, 1], got {eta}"),
                    ));
                }
                Ok(quadratic_timesteps(big_t, steps))
            }
        }
    }

    /// The reverse step from `x_t` to timestep `next` (`None`: to `x_0`) with the noise estimate
    /// `eps`: eq. 7 for the ancestral sampler (`next` must be `t - 1`), eq. 12 of DDIM otherwise.
    pub fn reverse_step(
        &self,
        method: SamplingMethod,
        xt: &[f32],
        t: usize,
        next: Option<usize>,
        eps: &[f32],
    ) -> ReverseStep {
        match method {
            SamplingMethod::Ancestral => ReverseStep {
                mean: self.posterior_mean(xt, t, eps),
                sigma: self.reverse_variance(t).sqrt(),
            },
            SamplingMethod::Ddim { eta, .. } => {
                let s = &self.schedule;
                let ab_t = s.alpha_bar(t);
                let ab_s = next.map_or(1.0, |n| s.alpha_bar(n));
                let sigma = eta * ((1.0 - ab_s) / (1.0 - ab_t) * (1.0 - ab_t / ab_s)).sqrt();
                let (a, b) = (ab_s.sqrt(), (1.0 - ab_s - sigma * sigma).max(0.0).sqrt());
                let mean = self
                    .predict_x0(xt, t, eps)
                    .iter()
                    .zip(eps)
                    .map(|(&x0, &e)| (a * x0 as f64 + b * e as f64) as f32)
                    .collect();
                ReverseStep { mean, sigma }
            }
        }
    }

    /// `x_next = mean + sigma z`.
    pub fn add_noise(mean: &[f32], sigma: f64, z: &[f32]) -> Vec<f32> {
        mean.iter()
            .zip(z)
            .map(|(&m, &z)| (m as f64 + sigma * z as f64) as f32)
            .collect()
    }
}

/// `n` distinct timesteps from `T - 1` down to 0, denser near 0: `t_k = round((T - 1) (k / (n - 1))^2)`
/// (the DDIM paper's quadratic selection), each raised to at least `t_{k-1} + 1` so that none
/// repeats where the spacing is finer than one step (`n = T` gives every timestep). It starts where
/// the ancestral sampler starts, and its fine steps at low noise are where a grasp's contacts are
/// settled.
///
/// The quadratic spacing gave the best `isaac` success of the unit-eta spacings tried on 10
/// steps, at the ancestral sampler's diversity (docs/results/README.md, "Sampling"). More noise
/// than eta = 1 buys success with a third of the diversity, and eta > 1 leaves DDIM's family (the
/// step's variance then exceeds `1 - abar_s`), so eta stays in [0, 1].
pub fn quadratic_timesteps(big_t: usize, n: usize) -> Vec<usize> {
    if n <= 1 {
        return vec![big_t.saturating_sub(1)];
    }
    let last = (big_t - 1) as f64;
    let mut up: Vec<usize> = Vec::with_capacity(n);
    for k in 0..n {
        let t = ((k as f64 / (n - 1) as f64).powi(2) * last).round() as usize;
        up.push(up.last().map_or(t, |&prev| t.max(prev + 1)));
    }
    up.reverse();
    up
}
