//! Ancestral DDPM sampling with physics guidance for any epsilon network, step for step the loop
//! of `model::Sampler` (paper eq. 7 and section 4.3), so that GAGrasp and the SceneDiffuser-like
//! model are sampled and guided identically:
//!
//! `mu = (x_t - beta_t / sqrt(1 - alpha_bar_t) eps_theta) / sqrt(alpha_t)`,
//! `mu_hat = mu - clip(lambda (dg/dx) grad_g L(g(mu)))` at the guided steps,
//! `x_{t-1} = mu_hat + sigma_t z`, with `x_T` and every `z` drawn from ChaCha8 seeded by the
//! sampling seed, batch by batch, in the same order as `model::Sampler`. (A test checks the two
//! loops agree bit for bit on GAGrasp's network.)

use crate::error::{BaselineError, Result};
use crate::frame::to_grasp;
use model::normalise::grasp_len;
use model::{Ddpm, GraspNormaliser, Guidance, SamplerOptions};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::Distribution;

/// `eps_theta` of a batch: flat normalised grasps `x [B * d]` and steps `t [B]` to `[B * d]`.
pub type NoisePredictor<'a> = dyn Fn(&[f32], &[usize]) -> Result<Vec<f32>> + 'a;

/// Draws `opts.n` grasps (object frame) about the cloud centroid `centroid`; see the module doc.
pub fn ancestral_sample(
    ddpm: &Ddpm,
    norm: &GraspNormaliser,
    centroid: [f64; 3],
    opts: &SamplerOptions,
    guidance: Option<&dyn Guidance>,
    predict: &NoisePredictor,
) -> Result<Vec<Vec<f64>>> {
    if opts.batch == 0 || !opts.guidance.is_finite() || opts.guidance < 0.0 {
        return Err(BaselineError::config(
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
            return Err(BaselineError::config(
                "sampler",
                "guidance > 0 needs a guidance term",
            ))
        }
    };
    let d = grasp_len(norm.joints());
    if guide.is_some() && d != 33 {
        return Err(BaselineError::config(
            "sampler",
            "guidance needs 33-D grasps",
        ));
    }
    let jac = norm.jacobian_diagonal();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let normal = rand_distr::StandardNormal;
    let mut out = Vec::with_capacity(opts.n);
    let mut left = opts.n;
    while left > 0 {
        let b = left.min(opts.batch);
        left -= b;
        let mut x: Vec<f32> = (0..b * d).map(|_| normal.sample(&mut rng)).collect();
        for t in (0..ddpm.steps()).rev() {
            let eps = predict(&x, &vec![t; b])?;
            if eps.len() != b * d {
                return Err(BaselineError::shape(
                    "noise prediction",
                    format!("{b} x {d} floats"),
                    eps.len().to_string(),
                ));
            }
            let mut mean = ddpm.posterior_mean(&x, t, &eps);
            if let Some(g) = guide.filter(|_| opts.guidance_last.is_none_or(|k| t < k)) {
                guide_mean(&mut mean, g, norm, centroid, &jac, opts)?;
            }
            let z: Vec<f32> = (0..b * d).map(|_| normal.sample(&mut rng)).collect();
            x = ddpm.step_from_mean(&mean, t, &z);
            if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                return Err(BaselineError::non_finite(
                    "sample",
                    format!("step {t}, grasp {}, component {}", i / d, i % d),
                ));
            }
        }
        out.extend(x.chunks_exact(d).map(|g| to_grasp(norm, g, centroid)));
    }
    Ok(out)
}

/// `mean -= clip(lambda (dg/dx) grad_g L(g(mean)))` per element; a grasp with a non-finite
/// gradient keeps its unguided mean, as in `model::Sampler`.
fn guide_mean(
    mean: &mut [f32],
    guidance: &dyn Guidance,
    norm: &GraspNormaliser,
    c: [f64; 3],
    jac: &[f64],
    opts: &SamplerOptions,
) -> Result<()> {
    let grasps: Vec<[f32; 33]> = mean
        .chunks_exact(33)
        .map(|x| {
            let g = norm.denormalise(x, c);
            core::array::from_fn(|i| g[i] as f32)
        })
        .collect();
    let grads = guidance.grad(&grasps)?;
    if grads.len() != grasps.len() {
        return Err(BaselineError::shape(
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
