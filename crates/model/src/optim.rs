//! Optimisation: AdamW with its moments exposed (so a checkpoint can hold them and `--resume` is
//! exact), global-norm gradient clipping, the warm-up + cosine learning rate, and EMA weights.

use crate::error::{ModelError, Result};
use candle_core::backprop::GradStore;
use candle_core::{Tensor, Var};
use serde::{Deserialize, Serialize};

/// AdamW hyper-parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdamWConfig {
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
    pub weight_decay: f64,
}

impl Default for AdamWConfig {
    fn default() -> Self {
        Self {
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay: 1e-2,
        }
    }
}

/// AdamW (Loshchilov & Hutter): `m = b1 m + (1 - b1) g`, `v = b2 v + (1 - b2) g^2`,
/// `theta -= lr (m / (1 - b1^k) / (sqrt(v / (1 - b2^k)) + eps) + wd theta)`.
#[derive(Debug)]
pub struct AdamW {
    cfg: AdamWConfig,
    params: Vec<(String, Var)>,
    m: Vec<Tensor>,
    v: Vec<Tensor>,
    steps: usize,
}

impl AdamW {
    /// An optimiser over `params` (named, in a fixed order) with zero moments.
    pub fn new(params: Vec<(String, Var)>, cfg: AdamWConfig) -> Result<Self> {
        let m = params
            .iter()
            .map(|(_, p)| p.as_tensor().zeros_like())
            .collect::<candle_core::Result<Vec<_>>>()?;
        Ok(Self {
            v: m.clone(),
            m,
            cfg,
            params,
            steps: 0,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &[(String, Var)] {
        &self.params
    }

    /// Updates taken so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The first and second moments, in parameter order.
    pub fn moments(&self) -> (&[Tensor], &[Tensor]) {
        (&self.m, &self.v)
    }

    /// Restores the moments and the update count (from a checkpoint).
    pub fn restore(&mut self, m: Vec<Tensor>, v: Vec<Tensor>, steps: usize) -> Result<()> {
        if m.len() != self.params.len() || v.len() != self.params.len() {
            return Err(ModelError::config(
                "optimiser state",
                format!(
                    "{} parameters, {} / {} moments",
                    self.params.len(),
                    m.len(),
                    v.len()
                ),
            ));
        }
        (self.m, self.v, self.steps) = (m, v, steps);
        Ok(())
    }

    /// The global gradient norm `sqrt(sum |g|^2)` (missing gradients count as zero).
    pub fn grad_norm(&self, grads: &GradStore) -> Result<f64> {
        let mut total = 0.0;
        for (_, p) in &self.params {
            if let Some(g) = grads.get(p.as_tensor()) {
                total += g
                    .sqr()?
                    .sum_all()?
                    .to_dtype(candle_core::DType::F64)?
                    .to_scalar::<f64>()?;
            }
        }
        Ok(total.sqrt())
    }

    /// One update at learning rate `lr`, the gradients scaled by `grad_scale` (clipping).
    pub fn step(&mut self, grads: &GradStore, lr: f64, grad_scale: f64) -> Result<()> {
        self.steps += 1;
        let k = self.steps as i32;
        let c = self.cfg;
        let (bc1, bc2) = (1.0 - c.beta1.powi(k), 1.0 - c.beta2.powi(k));
        for (i, (_, p)) in self.params.iter().enumerate() {
            let Some(g) = grads.get(p.as_tensor()) else {
                continue;
            };
            let g = (g * grad_scale)?;
            let m = ((&self.m[i] * c.beta1)? + (&g * (1.0 - c.beta1))?)?;
            let v = ((&self.v[i] * c.beta2)? + (g.sqr()? * (1.0 - c.beta2))?)?;
            let update = ((&m / bc1)? / ((&v / bc2)?.sqrt()? + c.eps)?)?;
            let theta = p.as_tensor();
            let next = (theta - ((update + (theta * c.weight_decay)?)? * lr)?)?;
            p.set(&next)?;
            self.m[i] = m;
            self.v[i] = v;
        }
        Ok(())
    }
}

/// Linear warm-up to `peak` over `warmup` steps, then cosine decay to `peak * min_ratio` at
/// `total`: `lr(k) = peak (k + 1) / warmup` for `k < warmup`, else
/// `peak (r + (1 - r) (1 + cos(pi u)) / 2)`, `u = (k - warmup) / (total - warmup)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LrSchedule {
    pub peak: f64,
    pub warmup: usize,
    pub total: usize,
    pub min_ratio: f64,
}

impl LrSchedule {
    /// The learning rate of update `k` (0-based).
    pub fn at(&self, k: usize) -> f64 {
        if k < self.warmup {
            return self.peak * (k + 1) as f64 / self.warmup as f64;
        }
        let span = self.total.saturating_sub(self.warmup).max(1);
        let u = ((k - self.warmup) as f64 / span as f64).min(1.0);
        let r = self.min_ratio;
        self.peak * (r + (1.0 - r) * 0.5 * (1.0 + (std::f64::consts::PI * u).cos()))
    }
}

/// Exponential moving average of the parameters, `e = d e + (1 - d) theta` with the warm-up decay
/// `d_k = min(decay, (1 + k) / (10 + k))`.
#[derive(Debug)]
pub struct Ema {
    decay: f64,
    shadow: Vec<Tensor>,
}

impl Ema {
    /// Starts at the current parameters.
    pub fn new(params: &[(String, Var)], decay: f64) -> Result<Self> {
        Ok(Self {
            decay,
            shadow: params
                .iter()
                .map(|(_, p)| p.as_tensor().detach().copy())
                .collect::<candle_core::Result<Vec<_>>>()?,
        })
    }

    /// The averaged weights, in parameter order.
    pub fn weights(&self) -> &[Tensor] {
        &self.shadow
    }

    /// Restores the averaged weights (from a checkpoint).
    pub fn restore(&mut self, shadow: Vec<Tensor>) -> Result<()> {
        if shadow.len() != self.shadow.len() {
            return Err(ModelError::config(
                "EMA state",
                format!("{} weights, expected {}", shadow.len(), self.shadow.len()),
            ));
        }
        self.shadow = shadow;
        Ok(())
    }

    /// The update after optimiser step `k` (0-based).
    pub fn update(&mut self, params: &[(String, Var)], k: usize) -> Result<()> {
        let d = self.decay.min((1 + k) as f64 / (10 + k) as f64);
        for (e, (_, p)) in self.shadow.iter_mut().zip(params) {
            *e = ((&*e * d)? + (p.as_tensor().detach() * (1.0 - d))?)?;
        }
        Ok(())
    }
}
