//! `GagraspGenerator`: GAGrasp (the `model` crate's equivariant DDPM) behind [`GraspGenerator`],
//! sampled by `model::Sampler` itself, without guidance through `sample` and with an optional
//! `model::Guidance` through [`IterativeGenerator::sample_guided`].

use crate::error::Result;
use crate::generator::{check_cloud, GraspGenerator, IterativeGenerator};
use candle_core::{DType, Device};
use hand::GraspSet;
use hand::HandModel;
use model::checkpoint::{sorted_params, Checkpoint, MODEL_FILE};
use model::{GraspDenoiser, GraspNormaliser, Guidance, ModelConfig, Sampler, SamplerOptions};
use std::path::Path;
use std::sync::Arc;

/// GAGrasp as a generator.
#[derive(Clone, Debug)]
pub struct GagraspGenerator {
    name: String,
    model: GraspDenoiser,
    normaliser: GraspNormaliser,
    parameters: usize,
}

impl GagraspGenerator {
    /// The EMA network of the GAGrasp checkpoint at `path` (see `model::pipeline::load_denoiser`),
    /// named `name`.
    pub fn open(name: &str, path: &Path, hand: Arc<HandModel>) -> Result<Self> {
        let ckpt = Checkpoint::open(path)?;
        let model = model::pipeline::load_denoiser(&ckpt, hand)?;
        let parameters = ckpt
            .tensors(MODEL_FILE)?
            .values()
            .map(|t| t.elem_count())
            .sum();
        Ok(Self {
            name: name.to_string(),
            model,
            normaliser: ckpt.meta.normaliser,
            parameters,
        })
    }

    /// A freshly initialised GAGrasp network of size `cfg` (parameters from `seed`), e.g. to
    /// count its parameters or as an untrained reference.
    pub fn untrained(
        name: &str,
        cfg: &ModelConfig,
        normaliser: &GraspNormaliser,
        hand: Option<Arc<HandModel>>,
        seed: u64,
    ) -> Result<Self> {
        let store = gatr::ParamStore::new(seed);
        let model = GraspDenoiser::new(
            store.var_builder(DType::F32, &Device::Cpu),
            cfg,
            normaliser,
            hand,
        )?;
        let parameters = sorted_params(store.var_map())?
            .iter()
            .map(|(_, p)| p.elem_count())
            .sum();
        Ok(Self {
            name: name.to_string(),
            model,
            normaliser: normaliser.clone(),
            parameters,
        })
    }

    /// The network.
    pub fn model(&self) -> &GraspDenoiser {
        &self.model
    }

    /// The normaliser.
    pub fn normaliser(&self) -> &GraspNormaliser {
        &self.normaliser
    }
}

impl GraspGenerator for GagraspGenerator {
    fn name(&self) -> &str {
        &self.name
    }

    fn parameter_count(&self) -> usize {
        self.parameters
    }

    fn cloud_points(&self) -> usize {
        self.model.config().cloud_points
    }

    fn sample(&self, cloud: &[[f64; 3]], n: usize, seed: u64) -> Result<GraspSet> {
        self.sample_guided(cloud, &SamplerOptions::ancestral(n, seed), None)
    }

    fn iterative(&self) -> Option<&dyn IterativeGenerator> {
        Some(self)
    }
}

impl IterativeGenerator for GagraspGenerator {
    fn sample_guided(
        &self,
        cloud: &[[f64; 3]],
        opts: &SamplerOptions,
        guidance: Option<&dyn Guidance>,
    ) -> Result<GraspSet> {
        check_cloud(cloud, 1)?;
        Ok(Sampler::new(&self.model, &self.normaliser)?.sample(cloud, opts, guidance)?)
    }
}
