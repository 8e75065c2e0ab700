//! The sampling flags every command that samples shares (`sample`, `demo`, `experiment`): one
//! per field of [`SamplerSettings`], whose defaults and checks they take.

use crate::choice;
use model::{GuidePoint, SamplerOptions, SamplerSettings};
use synth::PolishConfig;

fn defaults() -> SamplerSettings {
    SamplerSettings::default()
}

/// How to sample.
#[derive(Clone, Debug, clap::Args)]
pub struct SamplingFlags {
    /// Grasps to sample (per object).
    #[arg(long, default_value_t = defaults().n)]
    n: usize,
    /// Random seed (object samples and diffusion noise).
    #[arg(long, default_value_t = defaults().seed)]
    seed: u64,
    /// Physics guidance weight lambda (0: none).
    #[arg(long, default_value_t = defaults().guidance)]
    guidance: f64,
    /// Guide only the denoising steps at timesteps t < K (K >= 100: every step).
    #[arg(long, value_name = "K", default_value_t = defaults().guidance_last)]
    guidance_last: usize,
    /// Clip each guidance step (normalised units, > 0): the translation and each rotation column
    /// to norm <= CLIP, each joint to +-CLIP. The raw gradient of L_phys reaches 1e3 and more
    /// where fingers sink into the object, so unclipped steps would throw samples out of the
    /// network's range.
    #[arg(long, default_value_t = defaults().guidance_clip)]
    guidance_clip: f64,
    /// Weight of a penetration term added to the guidance loss (0: the paper's L_phys;
    /// `gagrasp refine` uses 0.1).
    #[arg(long, default_value_t = defaults().guidance_penetration)]
    guidance_penetration: f64,
    /// Sample with DDIM on N quadratically spaced steps of the trained T; 0: the paper's
    /// ancestral sampler on all T.
    #[arg(long, value_name = "N", default_value_t = defaults().ddim)]
    ddim: usize,
    /// DDIM's stochasticity eta in [0, 1] (0: deterministic given x_T; ignored with --ddim 0).
    #[arg(long, default_value_t = defaults().eta)]
    eta: f64,
    /// Where the physics gradient is taken: at the step's mean (the paper) or at the clean
    /// estimate x0_hat.
    #[arg(long, value_parser = choice::parser::<GuidePoint>(), default_value = defaults().guide_at.name())]
    guide_at: GuidePoint,
    /// Grasps denoised together (each batch draws its noise in turn).
    #[arg(long, default_value_t = defaults().batch)]
    batch: usize,
}

/// The post-sampling polish (`sample`, `demo`).
#[derive(Clone, Debug, clap::Args)]
pub struct PolishFlags {
    /// Steps of the polish after sampling: each grasp descends the synthesis energy (contact
    /// distance, penetration, self-penetration, joint limits, force closure on the thumb and
    /// finger pads) from where the model put it, so the hand ends on the surface instead of
    /// inside it; needs the object's mesh. 0: no polish.
    #[arg(long, value_name = "N", default_value_t = defaults().polish_steps)]
    polish_steps: usize,
    /// Grasps drawn and polished per grasp returned: the polished grasps of lowest synthesis
    /// energy are kept, the ones that hold most often, for K times the sampling and polish time.
    /// 1: every grasp drawn is returned.
    #[arg(long, value_name = "K", default_value_t = defaults().polish_oversample)]
    polish_oversample: usize,
}

impl PolishFlags {
    /// The polish these flags ask for (`None` for 0 steps), checked.
    pub fn polish(&self) -> anyhow::Result<Option<PolishConfig>> {
        Ok(SamplerSettings {
            polish_steps: self.polish_steps,
            polish_oversample: self.polish_oversample,
            ..defaults()
        }
        .polish()?)
    }
}

impl SamplingFlags {
    /// The options these flags give, each checked ([`SamplerSettings::options`]).
    pub fn options(&self) -> anyhow::Result<SamplerOptions> {
        let settings = SamplerSettings {
            n: self.n,
            seed: self.seed,
            guidance: self.guidance,
            guidance_last: self.guidance_last,
            guidance_clip: self.guidance_clip,
            guidance_penetration: self.guidance_penetration,
            ddim: self.ddim,
            eta: self.eta,
            guide_at: self.guide_at,
            batch: self.batch,
            ..defaults()
        };
        Ok(settings.options()?)
    }
}
