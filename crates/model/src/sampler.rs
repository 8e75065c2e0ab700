//! `Sampler`: reverse diffusion (ancestral DDPM, paper eq. 7, or DDIM) with the physics
//! refinement as guidance (paper section 4.3). At the guided steps the deterministic part of the
//! step is moved down the physics loss:
//!
//! `mu_hat = mu - clip(lambda (dg/dx)^T grad_g L_phys(g(mu)))`,
//!
//! a descent step on `L_phys` (the paper writes `+`; descent is `-`) taken in the normalised
//! variable `x` (the gradient is pulled back through the diagonal map `g(x)` of
//! [`crate::normalise`]), optionally clipped per element, then `x_next = mu_hat + sigma z`.
//!
//! [`sample_grasps`] is the loop for any epsilon network (the baselines' diffusion model uses
//! it too, so both are sampled and guided identically); [`Sampler`] runs it on GAGrasp's.

use crate::ddpm::{Ddpm, SamplingMethod};
use crate::denoiser::GraspDenoiser;
use crate::error::{ModelError, Result};
use crate::guidance::Guidance;
use crate::normalise::{centroid, grasp_len, GraspNormaliser};
use crate::progress::{SampleProgress, Silent};
use hand::GraspSet;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::Distribution;
use serde::Serialize;

/// Sampling settings. [`SamplerOptions::default`] holds the defaults of every command that
/// samples (`sample`, `demo`, `bench`, `experiment`); [`SamplerOptions::ancestral`] is the paper's
/// bare sampler.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SamplerOptions {
    /// Grasps to draw.
    pub n: usize,
    pub seed: u64,
    /// `lambda` (0: no guidance).
    pub guidance: f64,
    /// Guide only the steps at timesteps `t < K`; `None`: every step.
    pub guidance_last: Option<usize>,
    /// Clip `lambda (dg/dx)^T grad`: its translation and rotation columns to norm `<= clip`,
    /// each joint to `+-clip` (`None`: no clip).
    pub guidance_clip: Option<f64>,
    /// Weight of the penetration term added to the guidance loss (0: the paper's `L_phys`); read
    /// by whoever builds the loss ([`crate::pipeline::guidance_loss`]).
    pub guidance_penetration: f64,
    /// Grasps denoised together (each batch draws its noise in turn, so it changes the samples).
    pub batch: usize,
    /// Ancestral DDPM or DDIM.
    pub method: SamplingMethod,
    /// Where the physics gradient is taken.
    pub guide_at: GuidePoint,
}

impl Default for SamplerOptions {
    /// 64 grasps, seed 0, DDIM on 4 quadratically spaced steps with eta 1 (about 25 times faster
    /// than the ancestral sampler on all T = 100 steps; with the polish that `gagrasp sample`
    /// applies by default, as good as 8 steps: clean `strict` success 46.9% against 44.4% with
    /// the shipped model, 53.1% against 51.6% with the strict-set one, docs/results/precision.md;
    /// unpolished, 8 steps hold a little more often), unguided; with a guidance weight, guidance
    /// on the steps t < 20 with the paper's `L_phys`, each step clipped to 0.016 normalised
    /// units. The raw gradient of `L_phys` reaches 1e3 and more where fingers sink into the
    /// object, so the clip, not lambda, sets the step:
    /// 0.016 moves the root at most 0.42 mm per guided step at the shipped model's length scale
    /// (0.026 m), each normalised joint by about 0.01 rad. The measurements behind both choices
    /// are in docs/results/README.md, "Sampling".
    fn default() -> Self {
        SamplerOptions {
            n: 64,
            seed: 0,
            guidance: 0.0,
            guidance_last: Some(20),
            guidance_clip: Some(0.016),
            guidance_penetration: 0.0,
            batch: 64,
            method: SamplingMethod::Ddim { steps: 4, eta: 1.0 },
            guide_at: GuidePoint::Mean,
        }
    }
}

impl SamplerOptions {
    /// The paper's sampler: `n` grasps, seed `seed`, ancestral on every step, no guidance (with a
    /// weight set: on every step, unclipped), batches of 64.
    pub fn ancestral(n: usize, seed: u64) -> Self {
        Self {
            n,
            seed,
            guidance: 0.0,
            guidance_last: None,
            guidance_clip: None,
            guidance_penetration: 0.0,
            batch: 64,
            method: SamplingMethod::Ancestral,
            guide_at: GuidePoint::Mean,
        }
    }
}

/// The grasp at which guidance evaluates `grad L_phys` (the step is applied to the mean either way).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GuidePoint {
    /// The step's mean `mu` (the paper's eq.: `mu_hat = mu - lambda grad L(mu)`).
    #[default]
    Mean,
    /// The clean estimate `x0_hat = (x_t - sqrt(1 - abar_t) eps) / sqrt(abar_t)`: the physics of the
    /// grasp the step is heading to rather than of a still-noisy one (the network's Jacobian is not
    /// back-propagated through, as in universal / manifold-free guidance).
    PredictedX0,
}

impl GuidePoint {
    /// Both points, in the order the command line lists them.
    pub const ALL: [GuidePoint; 2] = [GuidePoint::Mean, GuidePoint::PredictedX0];

    /// The point's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            GuidePoint::Mean => "mean",
            GuidePoint::PredictedX0 => "x0",
        }
    }

    /// One line on the point.
    pub fn help(self) -> &'static str {
        match self {
            GuidePoint::Mean => {
                "The step's mean mu (the paper's eq.: mu_hat = mu - lambda grad L(mu))"
            }
            GuidePoint::PredictedX0 => "The clean estimate x0_hat of the step",
        }
    }
}

/// `eps_theta` of a batch: flat normalised grasps `x [B * d]` and timesteps `t [B]` to `[B * d]`,
/// failing with the caller's error type `E`.
pub type NoisePredictor<'a, E = ModelError> =
    dyn Fn(&[f32], &[usize]) -> std::result::Result<Vec<f32>, E> + 'a;

/// The Gaussian draws of a sampler (`x_T`, then one `z` per step): `len` floats per call.
pub type NoiseSource<'a> = dyn FnMut(usize) -> Vec<f32> + 'a;

/// Standard normal draws from ChaCha8 seeded by `seed`: the sampler's default noise.
pub fn seeded_noise(seed: u64) -> impl FnMut(usize) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    move |len| {
        (0..len)
            .map(|_| rand_distr::StandardNormal.sample(&mut rng))
            .collect()
    }
}

/// Draws `opts.n` grasps `[t, r6, q]` in the object frame about the cloud centroid `centroid`
/// with the noise predictor `predict`, guided by `guidance` when `opts.guidance > 0`. `x_T` and
/// every `z` come from ChaCha8 seeded by `opts.seed`, batch by batch.
pub fn sample_grasps<E: From<ModelError>>(
    ddpm: &Ddpm,
    norm: &GraspNormaliser,
    centroid: [f64; 3],
    opts: &SamplerOptions,
    guidance: Option<&dyn Guidance>,
    predict: &NoisePredictor<E>,
) -> std::result::Result<GraspSet, E> {
    let mut noise = seeded_noise(opts.seed);
    sample_grasps_with_noise(ddpm, norm, centroid, opts, guidance, predict, &mut noise)
}

/// [`sample_grasps`] with the Gaussian draws taken from `noise` (`opts.seed` unused), e.g. noise
/// moved by a rigid motion to check that the sampler is equivariant end to end.
pub fn sample_grasps_with_noise<E: From<ModelError>>(
    ddpm: &Ddpm,
    norm: &GraspNormaliser,
    centroid: [f64; 3],
    opts: &SamplerOptions,
    guidance: Option<&dyn Guidance>,
    predict: &NoisePredictor<E>,
    noise: &mut NoiseSource,
) -> std::result::Result<GraspSet, E> {
    let clip_ok = opts.guidance_clip.is_none_or(|c| c > 0.0 && c.is_finite());
    if opts.batch == 0 || !opts.guidance.is_finite() || opts.guidance < 0.0 || !clip_ok {
        return Err(ModelError::config(
            "sampler",
            format!(
                "batch {} / guidance {} / clip {:?} out of range",
                opts.batch, opts.guidance, opts.guidance_clip
            ),
        )
        .into());
    }
    let guide = match (opts.guidance > 0.0, guidance) {
        (false, _) => None,
        (true, Some(g)) => Some(g),
        (true, None) => {
            return Err(ModelError::config("sampler", "guidance > 0 needs a guidance term").into())
        }
    };
    let d = grasp_len(norm.joints());
    if let Some(g) = guide.filter(|g| g.dof() != norm.joints()) {
        return Err(ModelError::config(
            "sampler",
            format!(
                "guidance takes grasps of {} joints, the model samples {}",
                g.dof(),
                norm.joints()
            ),
        )
        .into());
    }
    let timesteps = ddpm.timesteps(opts.method)?;
    let mut out = GraspSet::new(norm.joints());
    let mut left = opts.n;
    while left > 0 {
        let b = left.min(opts.batch);
        left -= b;
        let mut x = noise(b * d);
        check_noise(&x, b * d)?;
        for (k, &t) in timesteps.iter().enumerate() {
            let eps = predict(&x, &vec![t; b])?;
            if eps.len() != b * d {
                return Err(ModelError::shape(
                    "noise prediction",
                    format!("{b} x {d} floats"),
                    eps.len().to_string(),
                )
                .into());
            }
            let eps = if ddpm.schedule().noises_fully() {
                clipped_noise(ddpm, &x, t, &eps, d)
            } else {
                eps
            };
            let next = timesteps.get(k + 1).copied();
            let mut step = ddpm.reverse_step(opts.method, &x, t, next, &eps);
            if let Some(g) = guide.filter(|_| opts.guidance_last.is_none_or(|last| t < last)) {
                let steps = match opts.guide_at {
                    GuidePoint::Mean => guidance_steps(&step.mean, g, norm, centroid, opts)?,
                    GuidePoint::PredictedX0 => {
                        let x0 = ddpm.predict_x0(&x, t, &eps);
                        guidance_steps(&x0, g, norm, centroid, opts)?
                    }
                };
                for (m, s) in step.mean.chunks_exact_mut(d).zip(steps) {
                    for (m, s) in m.iter_mut().zip(s.iter().flatten()) {
                        *m -= *s as f32;
                    }
                }
            }
            let z = noise(b * d);
            check_noise(&z, b * d)?;
            x = Ddpm::add_noise(&step.mean, step.sigma, &z);
            if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                return Err(ModelError::NonFinite {
                    what: "sample".into(),
                    detail: format!("step {t}, grasp {}, component {}", i / d, i % d),
                }
                .into());
            }
        }
        for g in x.chunks_exact(d) {
            out.push(&norm.decode_sample(g, centroid))
                .map_err(|e| E::from(ModelError::from(e)))?;
        }
    }
    Ok(out)
}

/// Largest norm of a clean estimate's normalised translation: 6 length scales (15.6 cm from the
/// centroid at the shipped model's scale; the fitted scale gives the training grasps a mean square
/// of 1 per component).
pub const X0_TRANSLATION_BOUND: f64 = 6.0;

/// Clips one normalised clean estimate `[t 3, r6 6, q n]` to where grasps live, with operations that
/// commute with rotations: the translation to norm [`X0_TRANSLATION_BOUND`], each rotation column
/// to norm 1, each joint to its limits `[-1, 1]` (DDPM's clip of `x0_hat` to the data's range).
pub fn clip_clean_estimate(x0: &mut [f32]) {
    let clip_norm = |v: &mut [f32], bound: f64| {
        let n = v.iter().map(|&c| f64::from(c).powi(2)).sum::<f64>().sqrt();
        if n > bound {
            v.iter_mut()
                .for_each(|c| *c = (f64::from(*c) * bound / n) as f32);
        }
    };
    clip_norm(&mut x0[..3], X0_TRANSLATION_BOUND);
    clip_norm(&mut x0[3..6], 1.0);
    clip_norm(&mut x0[6..9], 1.0);
    x0[9..].iter_mut().for_each(|q| *q = q.clamp(-1.0, 1.0));
}

/// The noise estimate that corresponds to the clipped clean estimate of `eps` at `x_t`:
/// `eps' = (x_t - sqrt(abar_t) clip(x0_hat)) / sqrt(1 - abar_t)`.
fn clipped_noise(ddpm: &Ddpm, xt: &[f32], t: usize, eps: &[f32], d: usize) -> Vec<f32> {
    let mut x0 = ddpm.predict_x0(xt, t, eps);
    x0.chunks_exact_mut(d).for_each(clip_clean_estimate);
    let ab = ddpm.schedule().alpha_bar(t);
    xt.iter()
        .zip(&x0)
        .map(|(&x, &c)| ((f64::from(x) - ab.sqrt() * f64::from(c)) / (1.0 - ab).sqrt()) as f32)
        .collect()
}

/// A draw of the noise source has the length asked for.
fn check_noise(z: &[f32], len: usize) -> Result<()> {
    if z.len() == len {
        Ok(())
    } else {
        Err(ModelError::shape(
            "sampler noise",
            format!("{len} floats"),
            z.len().to_string(),
        ))
    }
}

/// The guided steps `clip(lambda (dg/dx) grad_g L_phys(g(x)))` ([`clip_step`]) for each grasp of
/// `at` (the step's mean or the clean estimate, [`GuidePoint`]), to be subtracted from the mean. A
/// grasp whose physics gradient is not finite (the penalty simulation can overflow for a hand deep
/// inside the object) gets `None` and keeps its unguided mean for that step instead of stopping the
/// whole batch.
fn guidance_steps(
    at: &[f32],
    guidance: &dyn Guidance,
    norm: &GraspNormaliser,
    c: [f64; 3],
    opts: &SamplerOptions,
) -> Result<Vec<Option<Vec<f64>>>> {
    let d = grasp_len(norm.joints());
    // the gradient is taken at the f32 grasp the network works with
    let mut grasps = GraspSet::new(norm.joints());
    for x in at.chunks_exact(d) {
        let g: Vec<f64> = norm
            .denormalise(x, c)
            .iter()
            .map(|&v| f64::from(v as f32))
            .collect();
        grasps.push(&g)?;
    }
    let grads = guidance.grad(&grasps)?;
    if grads.len() != grasps.len() || grads.dof() != grasps.dof() {
        return Err(ModelError::shape(
            "guidance gradients",
            format!("{} grasps of {} floats", grasps.len(), d),
            format!("{} of {}", grads.len(), grads.width()),
        ));
    }
    Ok(grads
        .iter()
        .zip(at.chunks_exact(d))
        .map(|(g, x)| {
            // a gradient beyond f32's range, or a step beyond f64's, is as unusable as a
            // non-finite gradient: that grasp goes unguided this step
            let g32: Vec<f64> = g.iter().map(|&v| f64::from(v as f32)).collect();
            if !g32.iter().all(|v| v.is_finite()) {
                return None;
            }
            let pulled = norm.pullback(x, &g32);
            let mut step: Vec<f64> = pulled.iter().map(|p| opts.guidance * p).collect();
            if let Some(clip) = opts.guidance_clip {
                clip_step(&mut step, clip);
            }
            step.iter().all(|v| v.is_finite()).then_some(step)
        })
        .collect())
}

/// Clips a guidance step so that it commutes with rigid motions: the translation and each of the
/// two rotation columns (vectors under SO(3)) are scaled down to norm `<= clip`, each joint
/// (an invariant scalar) is clamped to `+-clip`. Clipping the vector parts element by element
/// would depend on the object's orientation and break the sampler's equivariance.
fn clip_step(step: &mut [f64], clip: f64) {
    for v in step[..9].chunks_exact_mut(3) {
        let mut n = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        if n.is_infinite() {
            // the squares overflowed: the norm scaled by the largest component, so that a
            // finite vector of any size clips to a finite one
            let m = v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
            n = m * v.iter().map(|a| (a / m).powi(2)).sum::<f64>().sqrt();
        }
        if n > clip {
            v.iter_mut().for_each(|a| *a *= clip / n);
        }
    }
    for q in &mut step[9..] {
        *q = q.clamp(-clip, clip);
    }
}

/// Draws grasps for one object with GAGrasp's network.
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
    /// frame, metres): the cloud is encoded once, then [`sample_grasps`] runs.
    pub fn sample(
        &self,
        cloud: &[[f64; 3]],
        opts: &SamplerOptions,
        guidance: Option<&dyn Guidance>,
    ) -> Result<GraspSet> {
        self.sample_observed(cloud, opts, guidance, &Silent)
    }

    /// [`Sampler::sample`], reporting each batch of `opts.batch` grasps to `progress` (the same
    /// grasps: each batch draws its noise in turn either way).
    pub fn sample_observed(
        &self,
        cloud: &[[f64; 3]],
        opts: &SamplerOptions,
        guidance: Option<&dyn Guidance>,
        progress: &dyn SampleProgress,
    ) -> Result<GraspSet> {
        let mut noise = seeded_noise(opts.seed);
        self.sample_in_batches(cloud, opts, guidance, &mut noise, progress)
    }

    /// [`Sampler::sample`] with the Gaussian draws taken from `noise`
    /// ([`sample_grasps_with_noise`]).
    pub fn sample_with_noise(
        &self,
        cloud: &[[f64; 3]],
        opts: &SamplerOptions,
        guidance: Option<&dyn Guidance>,
        noise: &mut NoiseSource,
    ) -> Result<GraspSet> {
        self.sample_in_batches(cloud, opts, guidance, noise, &Silent)
    }

    /// Encodes `cloud` once, then samples batch after batch, each batch's noise drawn from
    /// `noise` in turn (so the grasps are those of one [`sample_grasps_with_noise`] call).
    fn sample_in_batches(
        &self,
        cloud: &[[f64; 3]],
        opts: &SamplerOptions,
        guidance: Option<&dyn Guidance>,
        noise: &mut NoiseSource,
        progress: &dyn SampleProgress,
    ) -> Result<GraspSet> {
        let c = centroid(cloud);
        let points: Vec<[f32; 3]> = cloud
            .iter()
            .map(|&p| self.normaliser.normalise_point(p, c))
            .collect();
        let tokens = self.model.encode(&points)?;
        let predict = |x: &[f32], t: &[usize]| self.model.predict_noise_parallel(&tokens, x, t);
        progress.start(opts.n);
        let mut out = GraspSet::new(self.normaliser.joints());
        while out.len() < opts.n {
            let batch = SamplerOptions {
                n: (opts.n - out.len()).min(opts.batch.max(1)),
                ..*opts
            };
            let grasps = sample_grasps_with_noise(
                &self.ddpm,
                self.normaliser,
                c,
                &batch,
                guidance,
                &predict,
                noise,
            )?;
            out.extend(&grasps)?;
            progress.sampled(out.len());
        }
        progress.finish();
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_of_any_finite_size_clips_to_a_finite_one_of_the_clip_norm() {
        let mut step = vec![
            1e200, -1e200, 0.0, 3.0, 4.0, 0.0, 0.0, 0.0, 0.0, 1e300, -0.001,
        ];
        clip_step(&mut step, 0.5);
        assert!(step.iter().all(|v| v.is_finite()), "{step:?}");
        let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
        assert!((norm(&step[..3]) - 0.5).abs() < 1e-12, "{step:?}");
        assert!((step[0] + step[1]).abs() < 1e-12);
        assert!(
            (norm(&step[3..6]) - 0.5).abs() < 1e-12
                && (step[4] / step[3] - 4.0 / 3.0).abs() < 1e-12
        );
        assert_eq!(&step[6..], &[0.0, 0.0, 0.0, 0.5, -0.001]);
    }
}
