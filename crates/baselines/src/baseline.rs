//! `Baseline`: either baseline behind one type (what a checkpoint holds), its tagged config, and
//! the named presets of the paper's comparison.

use crate::error::{BaselineError, Result};
use crate::ffhnet::{FfhnetConfig, FfhnetLike};
use crate::generator::{GraspGenerator, IterativeGenerator};
use crate::latent_prior::LatentPrior;
use crate::scenediffuser::{SceneDiffuserConfig, SceneDiffuserLike};
use candle_core::{Tensor, Var};
use hand::GraspSet;
use model::data::ObjectGrasps;
use model::GraspNormaliser;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::str::FromStr;

/// A baseline's architecture, tagged by kind in JSON (`{"kind": "scenediffuser", ...}`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BaselineConfig {
    /// The SceneDiffuser-like DDPM.
    SceneDiffuser(SceneDiffuserConfig),
    /// The FFHNet-like cVAE.
    Ffhnet(FfhnetConfig),
}

impl BaselineConfig {
    /// The kind's name (`scene_diffuser`, `ffhnet`).
    pub fn kind(&self) -> &'static str {
        match self {
            BaselineConfig::SceneDiffuser(_) => "scene_diffuser",
            BaselineConfig::Ffhnet(_) => "ffhnet",
        }
    }

    /// Hand joints.
    pub fn joints(&self) -> usize {
        match self {
            BaselineConfig::SceneDiffuser(c) => c.joints,
            BaselineConfig::Ffhnet(c) => c.joints,
        }
    }

    /// Object cloud points.
    pub fn cloud_points(&self) -> usize {
        match self {
            BaselineConfig::SceneDiffuser(c) => c.cloud_points,
            BaselineConfig::Ffhnet(c) => c.cloud_points,
        }
    }
}

/// The named models of the comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// [`SceneDiffuserConfig::scene_diffuser`]: SceneDiffuser's real sizes (about 23 M).
    SceneDiffuser,
    /// [`SceneDiffuserConfig::matched`]: about GAGrasp's default parameter count.
    SceneDiffuserMatched,
    /// [`SceneDiffuserConfig::small`]: about the shipped GAGrasp's parameter count.
    SceneDiffuserSmall,
    /// [`FfhnetConfig::ffhnet`] with random-pose augmentation.
    Ffhnet,
    /// [`FfhnetConfig::ffhnet`] trained on canonical poses only.
    FfhnetCanonical,
    /// [`SceneDiffuserConfig::tiny`] on 256 points (smoke tests).
    SceneDiffuserTiny,
    /// [`FfhnetConfig::tiny`] on 256 points (smoke tests).
    FfhnetTiny,
}

impl Preset {
    /// Every preset, in table order.
    pub const ALL: [Preset; 7] = [
        Preset::SceneDiffuser,
        Preset::SceneDiffuserMatched,
        Preset::SceneDiffuserSmall,
        Preset::Ffhnet,
        Preset::FfhnetCanonical,
        Preset::SceneDiffuserTiny,
        Preset::FfhnetTiny,
    ];

    /// The preset's name (also the generator's name).
    pub fn name(self) -> &'static str {
        match self {
            Preset::SceneDiffuser => "scenediffuser",
            Preset::SceneDiffuserMatched => "scenediffuser-matched",
            Preset::SceneDiffuserSmall => "scenediffuser-small",
            Preset::Ffhnet => "ffhnet",
            Preset::FfhnetCanonical => "ffhnet-canonical",
            Preset::SceneDiffuserTiny => "scenediffuser-tiny",
            Preset::FfhnetTiny => "ffhnet-tiny",
        }
    }

    /// The preset's architecture.
    pub fn config(self) -> BaselineConfig {
        match self {
            Preset::SceneDiffuser => {
                BaselineConfig::SceneDiffuser(SceneDiffuserConfig::scene_diffuser())
            }
            Preset::SceneDiffuserMatched => {
                BaselineConfig::SceneDiffuser(SceneDiffuserConfig::matched())
            }
            Preset::SceneDiffuserSmall => {
                BaselineConfig::SceneDiffuser(SceneDiffuserConfig::small())
            }
            Preset::Ffhnet => BaselineConfig::Ffhnet(FfhnetConfig::ffhnet()),
            Preset::FfhnetCanonical => BaselineConfig::Ffhnet(FfhnetConfig {
                augment: false,
                ..FfhnetConfig::ffhnet()
            }),
            Preset::SceneDiffuserTiny => {
                BaselineConfig::SceneDiffuser(SceneDiffuserConfig::tiny(256))
            }
            Preset::FfhnetTiny => BaselineConfig::Ffhnet(FfhnetConfig::tiny(256)),
        }
    }
}

impl FromStr for Preset {
    type Err = BaselineError;

    fn from_str(s: &str) -> Result<Self> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| {
                BaselineError::config(
                    "baseline name",
                    format!(
                        "{s:?} is none of {}",
                        Preset::ALL.map(Preset::name).join(", ")
                    ),
                )
            })
    }
}

/// Either baseline.
#[derive(Clone, Debug)]
pub enum Baseline {
    /// The SceneDiffuser-like DDPM.
    SceneDiffuser(Box<SceneDiffuserLike>),
    /// The FFHNet-like cVAE.
    Ffhnet(Box<FfhnetLike>),
}

impl Baseline {
    /// A freshly initialised model of architecture `cfg` named `name` (parameters from `seed`).
    pub fn new(
        name: &str,
        cfg: &BaselineConfig,
        normaliser: &GraspNormaliser,
        seed: u64,
    ) -> Result<Self> {
        Ok(match cfg {
            BaselineConfig::SceneDiffuser(c) => Baseline::SceneDiffuser(Box::new(
                SceneDiffuserLike::new(name, c, normaliser, seed)?,
            )),
            BaselineConfig::Ffhnet(c) => {
                Baseline::Ffhnet(Box::new(FfhnetLike::new(name, c, normaliser, seed)?))
            }
        })
    }

    /// The preset `preset`, freshly initialised.
    pub fn from_preset(preset: Preset, normaliser: &GraspNormaliser, seed: u64) -> Result<Self> {
        Self::new(preset.name(), &preset.config(), normaliser, seed)
    }

    /// The architecture.
    pub fn config(&self) -> BaselineConfig {
        match self {
            Baseline::SceneDiffuser(m) => BaselineConfig::SceneDiffuser(m.net().config().clone()),
            Baseline::Ffhnet(m) => BaselineConfig::Ffhnet(m.net().config().clone()),
        }
    }

    /// The normaliser.
    pub fn normaliser(&self) -> &GraspNormaliser {
        match self {
            Baseline::SceneDiffuser(m) => m.normaliser(),
            Baseline::Ffhnet(m) => m.normaliser(),
        }
    }

    /// The parameters, sorted by name.
    pub fn params(&self) -> &[(String, Var)] {
        match self {
            Baseline::SceneDiffuser(m) => m.params(),
            Baseline::Ffhnet(m) => m.params(),
        }
    }

    /// The summed training loss of `picks` (indices into `object.grasps`) and its number of
    /// terms; the random draws (diffusion steps and noises, or the augmentation rotation and the
    /// reparameterisation noise) come from `rng`.
    pub fn object_loss(
        &self,
        object: &ObjectGrasps,
        picks: &[usize],
        rng: &mut ChaCha8Rng,
    ) -> Result<(Tensor, usize)> {
        let x0: Vec<&[f32]> = picks
            .iter()
            .map(|&i| {
                object.grasps.get(i).map(Vec::as_slice).ok_or_else(|| {
                    BaselineError::shape(
                        format!("grasps of {}", object.name),
                        format!("index below {}", object.grasps.len()),
                        i.to_string(),
                    )
                })
            })
            .collect::<Result<_>>()?;
        match self {
            Baseline::SceneDiffuser(m) => {
                let steps = m.net().config().diffusion.steps;
                let d = model::normalise::grasp_len(m.net().config().joints);
                let mut ts = Vec::with_capacity(x0.len());
                let mut eps = Vec::with_capacity(x0.len() * d);
                for _ in &x0 {
                    ts.push(rng.random_range(0..steps));
                    eps.extend((0..d).map(|_| rng.sample::<f32, _>(rand_distr::StandardNormal)));
                }
                m.noise_loss(&object.cloud, &x0, &ts, &eps)
            }
            Baseline::Ffhnet(m) => m.object_loss(&object.cloud, &x0, rng),
        }
    }

    /// The FFHNet-like model's fitted latent prior (`None` for it unfitted and for the DDPM).
    pub fn latent_prior(&self) -> Option<&LatentPrior> {
        match self {
            Baseline::SceneDiffuser(_) => None,
            Baseline::Ffhnet(m) => m.latent_prior(),
        }
    }

    /// Sets the latent prior read from a checkpoint; one given to the DDPM is an error.
    pub fn set_latent_prior(&mut self, prior: Option<LatentPrior>) -> Result<()> {
        match (self, prior) {
            (Baseline::Ffhnet(m), p) => m.set_latent_prior(p),
            (Baseline::SceneDiffuser(_), None) => Ok(()),
            (Baseline::SceneDiffuser(_), Some(_)) => Err(BaselineError::config(
                "latent prior",
                "the SceneDiffuser-like DDPM has no latent space",
            )),
        }
    }

    /// The model as a generator.
    pub fn generator(&self) -> &dyn GraspGenerator {
        match self {
            Baseline::SceneDiffuser(m) => m.as_ref(),
            Baseline::Ffhnet(m) => m.as_ref(),
        }
    }
}

impl GraspGenerator for Baseline {
    fn name(&self) -> &str {
        self.generator().name()
    }

    fn parameter_count(&self) -> usize {
        self.generator().parameter_count()
    }

    fn cloud_points(&self) -> usize {
        self.generator().cloud_points()
    }

    fn sample(&self, cloud: &[[f64; 3]], n: usize, seed: u64) -> Result<GraspSet> {
        self.generator().sample(cloud, n, seed)
    }

    fn iterative(&self) -> Option<&dyn IterativeGenerator> {
        self.generator().iterative()
    }
}
