//! `NoiseSchedule`: the variances `beta_t` of the forward process and the quantities derived from
//! them (Ho et al. 2020; paper eq. 5-6), indexed `t = 0 .. T-1` (step `t` here is step `t + 1` of
//! the papers).
//!
//! `alpha_t = 1 - beta_t`, `alpha_bar_t = prod_{s <= t} alpha_s`,
//! posterior `q(x_{t-1} | x_t, x_0) = N(c0_t x_0 + ct_t x_t, beta_tilde_t)` with
//! `c0_t = beta_t sqrt(alpha_bar_{t-1}) / (1 - alpha_bar_t)`,
//! `ct_t = (1 - alpha_bar_{t-1}) sqrt(alpha_t) / (1 - alpha_bar_t)`,
//! `beta_tilde_t = beta_t (1 - alpha_bar_{t-1}) / (1 - alpha_bar_t)`, and `alpha_bar_{-1} = 1`.

use crate::error::{ModelError, Result};
use serde::{Deserialize, Serialize};

/// How the betas are laid out.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BetaSchedule {
    /// `beta_t` linear from `start` to `end` (SceneDiffuser: 1e-4 to 1e-2 over T = 100).
    Linear { start: f64, end: f64 },
    /// Nichol & Dhariwal: `alpha_bar(t) = f(t) / f(0)`, `f(t) = cos^2((t / T + s) / (1 + s) pi / 2)`,
    /// `beta_t = min(1 - alpha_bar_t / alpha_bar_{t-1}, 0.999)`.
    Cosine { s: f64 },
}

/// The DDPM noise schedule, in f64.
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseSchedule {
    betas: Vec<f64>,
    alpha_bars: Vec<f64>,
}

impl NoiseSchedule {
    /// `steps` betas laid out by `kind`.
    pub fn new(steps: usize, kind: BetaSchedule) -> Result<Self> {
        if steps == 0 {
            return Err(ModelError::config(
                "noise schedule",
                "needs at least one step",
            ));
        }
        let betas: Vec<f64> = match kind {
            BetaSchedule::Linear { start, end } => {
                if !(0.0 < start && start <= end && end < 1.0) {
                    return Err(ModelError::config(
                        "noise schedule",
                        format!("linear betas need 0 < start <= end < 1, got {start}, {end}"),
                    ));
                }
                (0..steps)
                    .map(|t| {
                        if steps == 1 {
                            start
                        } else {
                            start + (end - start) * t as f64 / (steps - 1) as f64
                        }
                    })
                    .collect()
            }
            BetaSchedule::Cosine { s } => {
                if !(s >= 0.0 && s.is_finite()) {
                    return Err(ModelError::config(
                        "noise schedule",
                        format!("cosine offset s must be >= 0, got {s}"),
                    ));
                }
                let f = |t: f64| {
                    ((t / steps as f64 + s) / (1.0 + s) * std::f64::consts::FRAC_PI_2)
                        .cos()
                        .powi(2)
                };
                (0..steps)
                    .map(|t| (1.0 - f(t as f64 + 1.0) / f(t as f64)).clamp(0.0, 0.999))
                    .collect()
            }
        };
        let mut alpha_bars = Vec::with_capacity(steps);
        let mut acc = 1.0;
        for b in &betas {
            acc *= 1.0 - b;
            alpha_bars.push(acc);
        }
        Ok(Self { betas, alpha_bars })
    }

    /// SceneDiffuser's schedule: T = 100, linear betas 1e-4 to 1e-2.
    pub fn scene_diffuser() -> Self {
        Self::new(
            100,
            BetaSchedule::Linear {
                start: 1e-4,
                end: 1e-2,
            },
        )
        .expect("the SceneDiffuser schedule is valid")
    }

    /// `T`.
    pub fn steps(&self) -> usize {
        self.betas.len()
    }

    /// `beta_t`.
    pub fn beta(&self, t: usize) -> f64 {
        self.betas[t]
    }

    /// `alpha_t = 1 - beta_t`.
    pub fn alpha(&self, t: usize) -> f64 {
        1.0 - self.betas[t]
    }

    /// `alpha_bar_t`.
    pub fn alpha_bar(&self, t: usize) -> f64 {
        self.alpha_bars[t]
    }

    /// True when `x_T` keeps less than 1% of the data (`alpha_bar_{T-1} < 0.01`, the cosine
    /// schedule): sampling then starts where training ended, and its first steps divide the
    /// network's error by `sqrt(alpha_bar_t)`, so the sampler clips the clean estimate
    /// ([`crate::sampler::clip_clean_estimate`]). The linear betas to 0.01 keep 60%.
    pub fn noises_fully(&self) -> bool {
        self.alpha_bars.last().is_some_and(|&ab| ab < 0.01)
    }

    /// `alpha_bar_{t-1}`, with `alpha_bar_{-1} = 1`.
    pub fn alpha_bar_prev(&self, t: usize) -> f64 {
        if t == 0 {
            1.0
        } else {
            self.alpha_bars[t - 1]
        }
    }

    /// `(c0_t, ct_t)`: the posterior mean is `c0_t x_0 + ct_t x_t`.
    pub fn posterior_mean_coefs(&self, t: usize) -> (f64, f64) {
        let (ab, abp, b) = (self.alpha_bar(t), self.alpha_bar_prev(t), self.beta(t));
        (
            b * abp.sqrt() / (1.0 - ab),
            (1.0 - abp) * self.alpha(t).sqrt() / (1.0 - ab),
        )
    }

    /// `beta_tilde_t`, the posterior variance (0 at `t = 0`).
    pub fn posterior_variance(&self, t: usize) -> f64 {
        self.beta(t) * (1.0 - self.alpha_bar_prev(t)) / (1.0 - self.alpha_bar(t))
    }
}
