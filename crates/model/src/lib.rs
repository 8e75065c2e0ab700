//! GAGrasp's equivariant diffusion model (paper sections 3.2 to 4.3).
//!
//! * [`NoiseSchedule`], [`Ddpm`]: the DDPM of eq. 5-7, separate from the network;
//! * [`GraspNormaliser`]: grasps and clouds in the normalised centroid frame;
//! * [`GraspEmbedding`], [`ObjectEncoder`], [`GraspDenoiser`]: the SE(3)-equivariant epsilon
//!   network (GATr encoder with down-sampling run once per object, cross-attention decoder);
//! * [`CleanGraspLoss`]: the synthesis energy of the predicted clean grasp, a training loss;
//! * [`Trainer`]: grouped-by-object batches, AdamW with warm-up + cosine, EMA, gradient clipping,
//!   metrics CSV, atomic checkpoints and exact resume;
//! * [`Sampler`]: ancestral or DDIM sampling with physics guidance through the [`Guidance`] trait;
//! * [`SamplerSettings`]: the sampling settings as the command line and the Python package take
//!   them, one value each, with their defaults and checks;
//! * [`Checkpoint`]: safetensors + JSON;
//! * [`pipeline`]: the train and sample jobs behind `gagrasp train` and `gagrasp sample`;
//! * [`shipped`]: the shipped checkpoint, found from any folder.

pub mod checkpoint;
pub mod clean_loss;
pub mod config;
pub mod data;
pub mod ddpm;
pub mod denoiser;
pub mod embedding;
pub mod encoder;
pub mod error;
pub mod guidance;
pub mod normalise;
pub mod optim;
pub mod parallel;
pub mod pipeline;
pub mod progress;
pub mod sampler;
pub mod sampler_settings;
pub mod schedule;
pub mod shipped;
pub mod trainer;

pub use checkpoint::Checkpoint;
pub use clean_loss::{CleanGraspLoss, CleanLossConfig};
pub use config::{DiffusionConfig, ModelConfig, ModelSize, ScheduleKind};
pub use data::{GraspDataset, ObjectGrasps};
pub use ddpm::{Ddpm, ReverseStep, ReverseVariance, SamplingMethod};
pub use denoiser::GraspDenoiser;
pub use embedding::{GraspEmbedding, GraspTokens};
pub use encoder::{ObjectEncoder, ObjectTokens};
pub use error::{ModelError, Result};
pub use guidance::{Guidance, PhysGuidance};
pub use normalise::GraspNormaliser;
pub use parallel::{predict_in_chunks, sum_gradients, INFERENCE_CHUNK};
pub use sampler::{
    sample_grasps, sample_grasps_with_noise, seeded_noise, GuidePoint, NoisePredictor, NoiseSource,
    Sampler, SamplerOptions,
};
pub use sampler_settings::SamplerSettings;
pub use schedule::{BetaSchedule, NoiseSchedule};
pub use trainer::{TrainConfig, Trainer};
