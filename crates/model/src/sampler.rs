//! `Sampler`: ancestral DDPM sampling (paper eq. 7) with the physics refinement as guidance
//! (paper section 4.3): at the guided steps
//!
//! `mu_hat = mu - lambda (dg/dx)^T grad_g L_phys(g(mu))`,
//!
//! i.e. a descent step on `L_phys` (the paper writes `+`; descent is `-`) taken in the normalised
//! variable `x` (the gradient is pulled back through the diagonal map `g(x)` of
//! [`crate::normalise`]), optionally clipped per element, then `x_{t-1} = mu_hat + sigma_t z`.

use crate::ddpm::Ddpm;
use crate::denoiser::GraspDenoiser;
use crate::error::{ModelError, Result};
use crate::guidance::Guidance;
use crate::normalise::{centroid, grasp_len, GraspNormaliser};
use candle_core::DType;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::Distribution;

/// Sampling settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SamplerOptions {
    /// Grasps to draw.
    pub n: usize,
    pub seed: u64,
    /// `lambda` (0: no guidance).
    pub guidance: f64,
    /// Guide only the last `K` steps (`t < K`); `None`: every step.
    pub guidance_last: Option<usize>,
    /// Clip each element of `lambda (dg/dx)^T grad` to `+-clip` (`None`: no clip).
    pub guidance_clip: Option<f64>,
    /// Grasps denoised together.
    pub batch: usize,
}

impl SamplerOptions {
    /// `n` grasps, seed `seed`, no guidance, batches of 64.
    pub fn new(n: usize, seed: u64) -> Self {
        Self {
            n,
            seed,
            guidance: 0.0,
            guidance_last: None,
            guidance_clip: None,
            batch: 64,
        }
    }
}

/// Draws grasps for one object.
pub struct Sampler<'a> {
    model: &'a GraspDenoiser,
    ddpm: Ddpm,
    normaliser: &'a GraspNormaliser,
}

impl<'a> Sampler<'a> {
    /// A sampler over `model`'s diffusion.
    pub fn new(model: &'a GraspDenoiser, normaliser: &'a GraspNormaliser) -> Result<Self> {
        Ok(Self {
            ddpm: model.config().diffusion.ddpm()?,
            model,
            normaliser,
        })
    }

    /// `opts.n` grasps `[t, r6, q]` in the object frame for the object cloud `cloud` (object
    /// frame, metres), guided by `guidance` when `opts.guidance > 0`.
    pub fn sample(
        &self,
        cloud: &[[f64; 3]],
        opts: &SamplerOptions,
        guidance: Option<&dyn Guidance>,
    ) -> Result<Vec<Vec<f64>>> {
        if opts.batch == 0 || !opts.guidance.is_finite() || opts.guidance < 0.0 {
            return Err(ModelError::config(
                "sampler",
                format!(
                    "batch {} / guidance {} out of range",
                    opts.batch, opts.guidance
                ),
            ));
        }
        let guide = match (opts.guidance > 0.0, guidance) {
            (false, _) => None,
            (true, Some(g)) => Some(g),
            (true, None) => {
                return Err(ModelError::config(
                    "sampler",
                    "guidance > 0 needs a guidance term",
                ))
            }
        };
        let d = grasp_len(self.normaliser.joints());
        if guide.is_some() && d != 33 {
            return Err(ModelError::config("sampler", "guidance needs 33-D grasps"));
        }
        let c = centroid(cloud);
        let points: Vec<[f32; 3]> = cloud
            .iter()
            .map(|&p| self.normaliser.normalise_point(p, c))
            .collect();
        let tokens = self.model.encode(&points)?;
        let jac = self.normaliser.jacobian_diagonal();
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        let normal = rand_distr::StandardNormal;
        let mut out = Vec::with_capacity(opts.n);
        let mut left = opts.n;
        while left > 0 {
            let b = left.min(opts.batch);
            left -= b;
            let mut x: Vec<f32> = (0..b * d).map(|_| normal.sample(&mut rng)).collect();
            for t in (0..self.ddpm.steps()).rev() {
                let ts = vec![t; b];
                let eps = self
                    .model
                    .predict_noise(&tokens, &x, &ts)?
                    .to_dtype(DType::F32)?
                    .flatten_all()?
                    .to_vec1::<f32>()?;
                let mut mean = self.ddpm.posterior_mean(&x, t, &eps);
                if let Some(g) = guide.filter(|_| opts.guidance_last.is_none_or(|k| t < k)) {
                    self.guide(&mut mean, g, c, &jac, opts)?;
                }
                let z: Vec<f32> = (0..b * d).map(|_| normal.sample(&mut rng)).collect();
                x = self.ddpm.step_from_mean(&mean, t, &z);
                if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                    return Err(ModelError::NonFinite {
                        what: "sample".into(),
                        detail: format!("step {t}, grasp {}, component {}", i / d, i % d),
                    });
                }
            }
            out.extend(x.chunks_exact(d).map(|g| self.finish(g, c)));
        }
        Ok(out)
    }

    /// `mean -= lambda (dg/dx) grad_g L_phys(g(mean))`, clipped per element. A grasp whose
    /// physics gradient is not finite (the penalty simulation can overflow for a hand deep inside
    /// the object) keeps its unguided mean for that step instead of stopping the whole batch.
    fn guide(
        &self,
        mean: &mut [f32],
        guidance: &dyn Guidance,
        c: [f64; 3],
        jac: &[f64],
        opts: &SamplerOptions,
    ) -> Result<()> {
        let grasps: Vec<[f32; 33]> = mean
            .chunks_exact(33)
            .map(|x| {
                let g = self.normaliser.denormalise(x, c);
                core::array::from_fn(|i| g[i] as f32)
            })
            .collect();
        let grads = guidance.grad(&grasps)?;
        if grads.len() != grasps.len() {
            return Err(ModelError::shape(
                "guidance gradients",
                format!("{} grasps", grasps.len()),
                grads.len().to_string(),
            ));
        }
        for (x, g) in mean.chunks_exact_mut(33).zip(&grads) {
            if g.iter().any(|v| !v.is_finite()) {
                continue;
            }
            for i in 0..33 {
                let mut step = opts.guidance * jac[i] * f64::from(g[i]);
                if let Some(clip) = opts.guidance_clip {
                    step = step.clamp(-clip, clip);
                }
                x[i] -= step as f32;
            }
        }
        Ok(())
    }

    /// `x_0` to the object frame, with the rotation re-orthonormalised (MultiDex decoding) and
    /// the joints clamped to their limits.
    fn finish(&self, x: &[f32], c: [f64; 3]) -> Vec<f64> {
        let mut g = self.normaliser.denormalise(x, c);
        let r6: [f64; 6] = core::array::from_fn(|i| g[3 + i]);
        let r = hand::rot6d_to_matrix(&r6, hand::Rot6dDecoding::Symmetric);
        g[3..9].copy_from_slice(&hand::matrix_to_rot6d(&r));
        for (q, (lo, hi)) in g[9..].iter_mut().zip(
            self.normaliser
                .joint_lower
                .iter()
                .zip(&self.normaliser.joint_upper),
        ) {
            *q = q.clamp(*lo, *hi);
        }
        g
    }
}
