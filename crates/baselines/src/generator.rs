//! `GraspGenerator`: the one interface the experiments drive every model through (GAGrasp, the
//! SceneDiffuser-like DDPM, the FFHNet-like cVAE), and `IterativeGenerator` for the models whose
//! sampling is a chain of denoising steps and so accepts the physics guidance of paper section 4.3,
//! `mu_hat = mu - lambda (dg/dx)^T grad_g L_phys(g(mu))` (see `model::sampler`).

use crate::error::{BaselineError, Result};
use hand::GraspSet;
use model::{Guidance, SamplerOptions};

/// A trained (or freshly built) grasp generator conditioned on an object point cloud.
pub trait GraspGenerator {
    /// A short name for tables (`gagrasp`, `scenediffuser`, `scenediffuser-matched`, `ffhnet`, ...).
    fn name(&self) -> &str;

    /// Number of trainable scalars.
    fn parameter_count(&self) -> usize;

    /// The number of surface points the model was trained with (the cloud to pass to `sample`).
    fn cloud_points(&self) -> usize;

    /// `n` grasps `[t (3), r6 (6), q (joints)]` in the object frame (metres, radians) for the
    /// object cloud `cloud` (object frame, metres), deterministic in `seed`: rotation columns
    /// re-orthonormalised (MultiDex's symmetric decoding), joints clamped to their limits.
    fn sample(&self, cloud: &[[f64; 3]], n: usize, seed: u64) -> Result<GraspSet>;

    /// The same model as an [`IterativeGenerator`] when its sampling can be guided
    /// (`None` for one-shot generators such as the cVAE).
    fn iterative(&self) -> Option<&dyn IterativeGenerator> {
        None
    }
}

/// A generator that samples by iterative denoising and so can take the physics guidance.
pub trait IterativeGenerator: GraspGenerator {
    /// `opts.n` grasps (object frame) with `opts.seed`; when `opts.guidance = lambda > 0` the
    /// guided steps use `mu_hat = mu - lambda (dg/dx)^T grad_g L(g(mu))` with `guidance`'s
    /// gradient (clipped per element to `opts.guidance_clip`, only at `t < opts.guidance_last`).
    fn sample_guided(
        &self,
        cloud: &[[f64; 3]],
        opts: &SamplerOptions,
        guidance: Option<&dyn Guidance>,
    ) -> Result<GraspSet>;
}

/// Checks an object cloud: at least `min_points` points, all finite.
pub fn check_cloud(cloud: &[[f64; 3]], min_points: usize) -> Result<()> {
    if cloud.len() < min_points.max(1) {
        return Err(BaselineError::shape(
            "object cloud",
            format!("at least {} points", min_points.max(1)),
            cloud.len().to_string(),
        ));
    }
    if let Some(i) = cloud.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
        return Err(BaselineError::non_finite(
            "object cloud",
            format!("point {i} is {:?}", cloud[i]),
        ));
    }
    Ok(())
}
