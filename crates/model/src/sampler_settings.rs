//! [`SamplerOptions`] as the user gives them: one plain value per setting, named as `gagrasp
//! sample`'s flags (`--guidance-clip`) and the Python package's keyword arguments
//! (`guidance_clip`), with the defaults of [`SamplerOptions::default`] and the checks both
//! front ends share.

use crate::ddpm::SamplingMethod;
use crate::error::{ModelError, Result};
use crate::sampler::{GuidePoint, SamplerOptions};

/// The most grasps drawn per grasp kept: each is sampled and polished, so time grows with it.
pub const MAX_POLISH_OVERSAMPLE: usize = 16;

/// The sampling settings, one value each.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplerSettings {
    /// Grasps to sample (per object).
    pub n: usize,
    /// Random seed (object samples and diffusion noise).
    pub seed: u64,
    /// Physics guidance weight lambda (0: none).
    pub guidance: f64,
    /// Guide only the steps at timesteps `t < guidance_last` (at least T = 100: every step).
    pub guidance_last: usize,
    /// Clip of each guidance step (normalised units, > 0).
    pub guidance_clip: f64,
    /// Weight of the penetration term added to the guidance loss (0: the paper's `L_phys`).
    pub guidance_penetration: f64,
    /// DDIM on this many steps of the trained T; 0: the ancestral sampler on all T.
    pub ddim: usize,
    /// DDIM's stochasticity in [0, 1] (ignored with `ddim` 0).
    pub eta: f64,
    /// Where the physics gradient is taken.
    pub guide_at: GuidePoint,
    /// Grasps denoised together (each batch draws its noise in turn).
    pub batch: usize,
    /// Steps of the post-sampling polish on the synthesis energy (0: none; [`synth::polish`]).
    pub polish_steps: usize,
    /// Grasps drawn and polished per grasp kept, the lowest-energy ones kept
    /// ([`synth::PolishConfig::oversample`]; 1: every grasp).
    pub polish_oversample: usize,
}

impl Default for SamplerSettings {
    /// [`SamplerOptions::default`], one value per setting.
    fn default() -> Self {
        let o = SamplerOptions::default();
        let (ddim, eta) = match o.method {
            SamplingMethod::Ddim { steps, eta } => (steps, eta),
            SamplingMethod::Ancestral => (0, 0.0),
        };
        SamplerSettings {
            n: o.n,
            seed: o.seed,
            guidance: o.guidance,
            guidance_last: o.guidance_last.unwrap_or(usize::MAX),
            guidance_clip: o.guidance_clip.unwrap_or(f64::INFINITY),
            guidance_penetration: o.guidance_penetration,
            ddim,
            eta,
            guide_at: o.guide_at,
            batch: o.batch,
            polish_steps: synth::PolishConfig::default().steps,
            polish_oversample: synth::PolishConfig::default().oversample,
        }
    }
}

impl SamplerSettings {
    /// The polish these settings ask for: [`synth::PolishConfig`]'s defaults with `polish_steps`
    /// steps and `polish_oversample`; `None` for 0 steps. An error names the flag.
    pub fn polish(&self) -> Result<Option<synth::PolishConfig>> {
        if !(1..=MAX_POLISH_OVERSAMPLE).contains(&self.polish_oversample) {
            return Err(ModelError::config(
                "--polish-oversample",
                format!(
                    "{}: expected 1 to {MAX_POLISH_OVERSAMPLE} grasps drawn per grasp kept",
                    self.polish_oversample
                ),
            ));
        }
        Ok((self.polish_steps > 0).then(|| synth::PolishConfig {
            steps: self.polish_steps,
            oversample: self.polish_oversample,
            ..synth::PolishConfig::default()
        }))
    }

    /// The options these settings give, each checked; an error names the setting by its flag.
    pub fn options(&self) -> Result<SamplerOptions> {
        let bad = |flag: &str, message: String| Err(ModelError::config(flag, message));
        if self.n == 0 {
            return bad("--n", "0: expected at least 1 grasp".into());
        }
        if self.batch == 0 {
            return bad("--batch", "0: expected at least 1 grasp per batch".into());
        }
        if !(self.guidance >= 0.0 && self.guidance.is_finite()) {
            return bad(
                "--guidance",
                format!("{}: expected a finite weight >= 0", self.guidance),
            );
        }
        if !(self.guidance_clip > 0.0 && self.guidance_clip.is_finite()) {
            return bad(
                "--guidance-clip",
                format!(
                    "{}: expected a finite clip > 0 (unclipped guidance steps leave the network's range)",
                    self.guidance_clip
                ),
            );
        }
        if !(self.guidance_penetration >= 0.0 && self.guidance_penetration.is_finite()) {
            return bad(
                "--guidance-penetration",
                format!(
                    "{}: expected a finite weight >= 0",
                    self.guidance_penetration
                ),
            );
        }
        if !(0.0..=1.0).contains(&self.eta) {
            return bad("--eta", format!("{}: expected a value in [0, 1]", self.eta));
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_settings_give_the_default_options() {
        assert_eq!(
            SamplerSettings::default().options().unwrap(),
            SamplerOptions::default()
        );
    }

    #[test]
    fn each_bad_value_is_refused_naming_its_flag() {
        let d = SamplerSettings::default();
        let cases = [
            ("--n", SamplerSettings { n: 0, ..d }),
            ("--batch", SamplerSettings { batch: 0, ..d }),
            (
                "--guidance",
                SamplerSettings {
                    guidance: -1.0,
                    ..d
                },
            ),
            (
                "--guidance",
                SamplerSettings {
                    guidance: f64::NAN,
                    ..d
                },
            ),
            (
                "--guidance-clip",
                SamplerSettings {
                    guidance_clip: 0.0,
                    ..d
                },
            ),
            (
                "--guidance-clip",
                SamplerSettings {
                    guidance_clip: f64::INFINITY,
                    ..d
                },
            ),
            (
                "--guidance-penetration",
                SamplerSettings {
                    guidance_penetration: -0.1,
                    ..d
                },
            ),
            ("--eta", SamplerSettings { eta: 1.5, ..d }),
        ];
        for (flag, settings) in cases {
            match settings.options() {
                Err(ModelError::Config { what, .. }) => assert_eq!(what, flag),
                other => panic!("{flag}: {other:?}"),
            }
        }
    }

    #[test]
    fn the_polish_takes_its_steps_and_oversampling_and_refuses_a_bad_factor() {
        let d = SamplerSettings::default();
        let polish = SamplerSettings {
            polish_steps: 300,
            polish_oversample: 3,
            ..d
        }
        .polish()
        .unwrap()
        .unwrap();
        assert_eq!((polish.steps, polish.oversample), (300, 3));
        let none = SamplerSettings {
            polish_steps: 0,
            ..d
        };
        assert_eq!(none.polish().unwrap(), None);
        for bad in [0, MAX_POLISH_OVERSAMPLE + 1] {
            let settings = SamplerSettings {
                polish_oversample: bad,
                ..d
            };
            match settings.polish() {
                Err(ModelError::Config { what, .. }) => assert_eq!(what, "--polish-oversample"),
                other => panic!("{bad}: {other:?}"),
            }
        }
    }
}
