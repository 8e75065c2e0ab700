//! `LatentPrior`: a Gaussian fitted to a VAE's aggregate posterior, drawn from instead of
//! `N(0, I)` when sampling (ex-post density estimation; Ghosh et al. 2020, "From variational to
//! deterministic autoencoders", section 4).
//!
//! Given posterior means `mu_k` and variances `sigma_k^2` of `N` training points, the aggregate
//! posterior `q(z) = 1/N sum_k N(mu_k, diag sigma_k^2)` has mean `m = 1/N sum_k mu_k` and covariance
//! `C = 1/N sum_k (mu_k - m)(mu_k - m)^T + diag(1/N sum_k sigma_k^2)`; the prior is `N(m, C)`, drawn
//! as `z = m + L e` with `C = L L^T` (Cholesky) and `e ~ N(0, I)`.
//!
//! Why (measured on the FFHNet-like cVAE of `runs/experiments/ffhnet-f1-s1800-seed0`, 1,800
//! updates, with `examples/ffhnet_latent.rs`): with FFHNet's KL weight 5e-3 the encoder spreads
//! its means to a standard deviation of about 3 per latent dimension with sigma ~ 0.1, so
//! `N(0, I)` covers only the core of the region the decoder was trained on. Decoded prior samples
//! have a spread of 0.056 (normalised units, mean per-coordinate standard deviation over one
//! object's grasps), the decoded posterior means 0.166, samples of the fitted prior 0.174, the
//! data 0.340. It is not what holds that model back: on the 10 test objects x 64 grasps the fitted
//! prior raised joint diversity from 0.005 to 0.016 rad and lowered `isaac` success from 6.1% to
//! 1.2%, because the decoder underfits (its reconstructions have half the data's spread). So
//! training does not fit one, and the FFHNet-like baseline samples `N(0, I)` as FFHNet does.

use crate::error::{BaselineError, Result};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// `N(m, L L^T)` over the latent space.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LatentPrior {
    /// `m`.
    pub mean: Vec<f64>,
    /// `L`, lower triangular, row-major rows.
    pub scale_tril: Vec<Vec<f64>>,
}

impl LatentPrior {
    /// Fits the aggregate posterior of `means` and `variances` (one row of `d` values per
    /// training point each).
    pub fn fit(means: &[Vec<f64>], variances: &[Vec<f64>]) -> Result<Self> {
        let n = means.len();
        let d = means.first().map_or(0, Vec::len);
        if n < 2 || d == 0 || variances.len() != n {
            return Err(BaselineError::shape(
                "latent prior fit",
                "at least 2 rows of means and as many of variances",
                format!("{n} means, {} variances", variances.len()),
            ));
        }
        if let Some(bad) = means
            .iter()
            .chain(variances)
            .find(|r| r.len() != d || r.iter().any(|v| !v.is_finite()))
        {
            return Err(BaselineError::non_finite(
                "latent prior fit",
                format!("a row of {} values, expected {d} finite ones", bad.len()),
            ));
        }
        let nf = n as f64;
        let mean: Vec<f64> = (0..d)
            .map(|j| means.iter().map(|r| r[j]).sum::<f64>() / nf)
            .collect();
        let mut cov = vec![vec![0.0; d]; d];
        for r in means {
            for i in 0..d {
                for j in 0..=i {
                    cov[i][j] += (r[i] - mean[i]) * (r[j] - mean[j]) / nf;
                }
            }
        }
        for (i, row) in cov.iter_mut().enumerate() {
            row[i] += variances.iter().map(|v| v[i]).sum::<f64>() / nf;
        }
        Ok(Self {
            scale_tril: cholesky(&cov)?,
            mean,
        })
    }

    /// The latent dimension.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Checks shapes and finiteness (a prior read from a checkpoint).
    pub fn validate(&self, latent: usize) -> Result<()> {
        let ok = self.mean.len() == latent
            && self.scale_tril.len() == latent
            && self.scale_tril.iter().all(|r| r.len() == latent)
            && self
                .mean
                .iter()
                .chain(self.scale_tril.iter().flatten())
                .all(|v| v.is_finite());
        if ok {
            Ok(())
        } else {
            Err(BaselineError::shape(
                "latent prior",
                format!("a finite mean of {latent} and a {latent}x{latent} scale"),
                format!("a mean of {}", self.mean.len()),
            ))
        }
    }

    /// One draw `m + L e`.
    pub fn sample(&self, rng: &mut impl Rng) -> Vec<f64> {
        let e: Vec<f64> = (0..self.dim())
            .map(|_| rng.sample(rand_distr::StandardNormal))
            .collect();
        self.mean
            .iter()
            .zip(&self.scale_tril)
            .map(|(m, row)| m + row.iter().zip(&e).map(|(l, e)| l * e).sum::<f64>())
            .collect()
    }
}

/// The lower-triangular `L` with `L L^T = a` (only the lower triangle of `a` is read).
fn cholesky(a: &[Vec<f64>]) -> Result<Vec<Vec<f64>>> {
    let d = a.len();
    let mut l = vec![vec![0.0; d]; d];
    for i in 0..d {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let p = a[i][i] - s;
                if p <= 0.0 || !p.is_finite() {
                    return Err(BaselineError::non_finite(
                        "latent prior fit",
                        format!("the covariance is not positive definite (pivot {i}: {p})"),
                    ));
                }
                l[i][i] = p.sqrt();
            } else {
                l[i][j] = (a[i][j] - s) / l[j][j];
            }
        }
    }
    Ok(l)
}
