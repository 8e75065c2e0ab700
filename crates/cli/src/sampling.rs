//! The sampling flags every command that samples shares (`sample`, `demo`, `experiment`), with
//! the defaults of [`SamplerOptions::default`].

use crate::choice;
use anyhow::bail;
use model::{GuidePoint, SamplerOptions, SamplingMethod};

fn defaults() -> SamplerOptions {
    SamplerOptions::default()
}

fn default_ddim_steps() -> usize {
    match defaults().method {
        SamplingMethod::Ddim { steps, .. } => steps,
        SamplingMethod::Ancestral => 0,
    }
}

fn default_eta() -> f64 {
    match defaults().method {
        SamplingMethod::Ddim { eta, .. } => eta,
        SamplingMethod::Ancestral => 0.0,
    }
}

/// How to sample.
#[derive(Clone, Debug, clap::Args)]
pub struct SamplingFlags {
    /// Grasps to sample (per object).
    #[arg(long, default_value_t = defaults().n)]
    pub n: usize,
    /// Random seed (object samples and diffusion noise).
    #[arg(long, default_value_t = defaults().seed)]
    pub seed: u64,
    /// Physics guidance weight lambda (0: none).
    #[arg(long, default_value_t = defaults().guidance)]
    guidance: f64,
    /// Guide only the denoising steps at timesteps t < K (K >= 100: every step).
    #[arg(long, value_name = "K", default_value_t = defaults().guidance_last.unwrap_or(usize::MAX))]
    guidance_last: usize,
    /// Clip each guidance step (normalised units, > 0): the translation and each rotation column
    /// to norm <= CLIP, each joint to +-CLIP. The raw gradient of L_phys reaches 1e3 and more
    /// where fingers sink into the object, so unclipped steps would throw samples out of the
    /// network's range.
    #[arg(long, default_value_t = defaults().guidance_clip.unwrap_or(f64::INFINITY))]
    guidance_clip: f64,
    /// Weight of a penetration term added to the guidance loss (0: the paper's L_phys;
    /// `gagrasp refine` uses 0.1).
    #[arg(long, default_value_t = defaults().guidance_penetration)]
    guidance_penetration: f64,
    /// Sample with DDIM on N quadratically spaced steps of the trained T; 0: the paper's
    /// ancestral sampler on all T.
    #[arg(long, value_name = "N", default_value_t = default_ddim_steps())]
    ddim: usize,
    /// DDIM's stochasticity eta in [0, 1] (0: deterministic given x_T; ignored with --ddim 0).
    #[arg(long, default_value_t = default_eta())]
    eta: f64,
    /// Where the physics gradient is taken: at the step's mean (the paper) or at the clean
    /// estimate x0_hat.
    #[arg(long, value_parser = choice::parser::<GuidePoint>(), default_value = defaults().guide_at.name())]
    guide_at: GuidePoint,
    /// Grasps denoised together (each batch draws its noise in turn).
    #[arg(long, default_value_t = defaults().batch)]
    batch: usize,
}

impl SamplingFlags {
    /// The options these flags give, each checked.
    pub fn options(&self) -> anyhow::Result<SamplerOptions> {
        if self.n == 0 || self.batch == 0 {
            bail!("--n and --batch must be at least 1");
        }
        if !(self.guidance >= 0.0 && self.guidance.is_finite()) {
            bail!(
                "--guidance {} must be a finite, non-negative weight",
                self.guidance
            );
        }
        if !(self.guidance_clip > 0.0 && self.guidance_clip.is_finite()) {
            bail!(
                "--guidance-clip {}: expected a finite clip > 0 (unclipped guidance steps leave the network's range)",
                self.guidance_clip
            );
        }
        if !(0.0..=1.0).contains(&self.eta) {
            bail!("--eta {}: expected a value in [0, 1]", self.eta);
        }
        Ok(SamplerOptions {
            n: self.n,
            seed: self.seed,
            guidance: self.guidance,
            guidance_last: Some(self.guidance_last),
            guidance_clip: Some(self.guidance_clip),
            guidance_penetration: self.guidance_penetration,
            batch: self.batch,
            method: match self.ddim {
                0 => SamplingMethod::Ancestral,
                steps => SamplingMethod::Ddim {
                    steps,
                    eta: self.eta,
                },
            },
            guide_at: self.guide_at,
        })
    }
}
