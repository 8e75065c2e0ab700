//! The baselines of GAGrasp's comparison (paper Table I, Fig. 3), in the same code base, on the
//! same data and normalised centroid frame as the `model` crate:
//!
//! * [`SceneDiffuserLike`]: a non-equivariant conditional DDPM (PointNet++ SSG encoder,
//!   transformer denoiser with cross-attention), at SceneDiffuser's sizes or GAGrasp's
//!   parameter count;
//! * [`FfhnetLike`]: FFHNet's cVAE on basis-point-set features, with random-pose augmentation;
//! * [`GagraspGenerator`]: GAGrasp itself, through `model::Sampler`;
//! * [`GraspGenerator`] / [`IterativeGenerator`]: the one interface the experiments drive them
//!   by, the second with the physics guidance of the diffusion models;
//! * [`BaselineTrainer`]: AdamW + cosine + clipping + EMA on batches grouped by object,
//!   deterministic by seed; [`checkpoint`]: safetensors + JSON, atomic.

pub mod baseline;
pub mod bps;
pub mod checkpoint;
pub mod control;
pub mod error;
pub mod ffhnet;
pub mod frame;
pub mod gagrasp;
pub mod generator;
pub mod latent_prior;
pub mod layers;
pub mod pointnet;
pub mod scenediffuser;
pub mod trainer;

pub use baseline::{Baseline, BaselineConfig, Preset};
pub use bps::BasisPointSet;
pub use control::TrainingGrasps;
pub use error::{BaselineError, Result};
pub use ffhnet::{FfhnetConfig, FfhnetLike};
pub use gagrasp::GagraspGenerator;
pub use generator::{GraspGenerator, IterativeGenerator};
pub use latent_prior::LatentPrior;
pub use scenediffuser::{SceneDiffuserConfig, SceneDiffuserLike};
pub use trainer::{train, BaselineTrainer};
