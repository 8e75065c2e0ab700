//! `ModelConfig`: the network's widths and depths and the diffusion settings, saved as JSON with
//! every checkpoint.

use crate::clean_loss::CleanLossConfig;
use crate::ddpm::{Ddpm, ReverseVariance};
use crate::error::{ModelError, Result};
use crate::optim::{AdamWConfig, LrSchedule};
use crate::schedule::{BetaSchedule, NoiseSchedule};
use serde::{Deserialize, Serialize};

/// The diffusion process.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiffusionConfig {
    /// `T`.
    pub steps: usize,
    pub betas: BetaSchedule,
    pub variance: ReverseVariance,
}

impl Default for DiffusionConfig {
    /// SceneDiffuser's: T = 100, linear betas 1e-4 to 1e-2, posterior variance.
    fn default() -> Self {
        Self {
            steps: 100,
            betas: BetaSchedule::Linear {
                start: 1e-4,
                end: 1e-2,
            },
            variance: ReverseVariance::Posterior,
        }
    }
}

impl DiffusionConfig {
    /// The DDPM this describes.
    pub fn ddpm(&self) -> Result<Ddpm> {
        Ok(Ddpm::new(
            NoiseSchedule::new(self.steps, self.betas)?,
            self.variance,
        ))
    }
}

/// Widths and depths of the GAGrasp network (paper Fig. 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelConfig {
    /// Hand joints `n` (24 for the ShadowHand).
    pub joints: usize,
    /// Multivector channels of the residual streams.
    pub mv_channels: usize,
    /// Scalar channels of the residual streams.
    pub s_channels: usize,
    /// Attention heads.
    pub heads: usize,
    /// Object cloud points (2048).
    pub cloud_points: usize,
    /// Tokens kept by each down-sampling stage of the encoder (2048 -> 512 -> 128).
    pub encoder_samples: Vec<usize>,
    /// Neighbours max-pooled per kept token.
    pub encoder_neighbours: usize,
    /// GATr blocks after each down-sampling stage.
    pub encoder_blocks: Vec<usize>,
    /// Decoder blocks (cross-attention to the object, then self-attention among a grasp's
    /// tokens when it has keypoint tokens).
    pub decoder_blocks: usize,
    /// Sinusoidal time features.
    pub time_dim: usize,
    /// Hand keypoints from forward kinematics of `x_t` as extra grasp tokens.
    pub keypoints: bool,
    /// With keypoints: each keypoint token also carries its nearest object cloud point, the
    /// offset to it and its distance ([`crate::embedding`]). Absent in older checkpoints (off).
    #[serde(default)]
    pub surface: bool,
    /// The pseudoscalar input channel that breaks mirror symmetry.
    pub symmetry_breaking: bool,
    pub diffusion: DiffusionConfig,
}

impl Default for ModelConfig {
    /// The default size: 3.31 M parameters (3,308,315); 5.0 M (5,011,099) with keypoint tokens and
    /// surface features, as the default-size checkpoint was trained.
    fn default() -> Self {
        Self {
            joints: 24,
            mv_channels: 32,
            s_channels: 96,
            heads: 8,
            cloud_points: 2048,
            encoder_samples: vec![512, 128],
            encoder_neighbours: 16,
            encoder_blocks: vec![2, 3],
            decoder_blocks: 6,
            time_dim: 32,
            keypoints: false,
            surface: false,
            symmetry_breaking: true,
            diffusion: DiffusionConfig::default(),
        }
    }
}

impl ModelConfig {
    /// A small network for laptop-CPU training runs.
    pub fn small() -> Self {
        Self {
            mv_channels: 16,
            s_channels: 48,
            heads: 4,
            encoder_blocks: vec![1, 2],
            decoder_blocks: 4,
            ..Self::default()
        }
    }

    /// A tiny network for tests: `cloud_points` points, 2 stages of down-sampling.
    pub fn tiny(cloud_points: usize) -> Self {
        Self {
            mv_channels: 4,
            s_channels: 8,
            heads: 2,
            cloud_points,
            encoder_samples: vec![cloud_points / 4, cloud_points / 16],
            encoder_neighbours: 4,
            encoder_blocks: vec![1, 1],
            decoder_blocks: 2,
            time_dim: 8,
            ..Self::default()
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(ModelError::config("model config", m));
        if self.mv_channels == 0 || self.s_channels == 0 || self.heads == 0 {
            return bad(format!(
                "widths must be positive: mv {}, s {}, heads {}",
                self.mv_channels, self.s_channels, self.heads
            ));
        }
        if self.encoder_samples.len() != self.encoder_blocks.len() {
            return bad(format!(
                "encoder_samples {:?} and encoder_blocks {:?} need one entry per stage",
                self.encoder_samples, self.encoder_blocks
            ));
        }
        let mut prev = self.cloud_points;
        for &m in &self.encoder_samples {
            if m == 0 || m > prev || self.encoder_neighbours > prev {
                return bad(format!(
                    "down-sampling {prev} -> {m} tokens with {} neighbours is impossible",
                    self.encoder_neighbours
                ));
            }
            prev = m;
        }
        if self.surface && !self.keypoints {
            return bad("surface features ride on the keypoint tokens: they need keypoints".into());
        }
        if self.encoder_neighbours == 0 || self.decoder_blocks == 0 {
            return bad("encoder_neighbours and decoder_blocks must be positive".into());
        }
        if self.time_dim == 0 || !self.time_dim.is_multiple_of(2) {
            return bad(format!(
                "time_dim must be even and positive, got {}",
                self.time_dim
            ));
        }
        if self.diffusion.steps == 0 {
            return bad("the diffusion needs at least one step".into());
        }
        Ok(())
    }
}

/// Network size presets (`gagrasp train --size`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ModelSize {
    /// About 5.0 M parameters ([`ModelConfig::default`]).
    #[default]
    Default,
    /// A small network ([`ModelConfig::small`]).
    Small,
    /// A tiny network for smoke tests ([`ModelConfig::tiny`] on 256 points).
    Tiny,
}

impl ModelSize {
    /// Every preset, in the order the command line lists them.
    pub const ALL: [ModelSize; 3] = [ModelSize::Default, ModelSize::Small, ModelSize::Tiny];

    /// The preset's config.
    pub fn config(self) -> ModelConfig {
        match self {
            ModelSize::Default => ModelConfig::default(),
            ModelSize::Small => ModelConfig::small(),
            ModelSize::Tiny => ModelConfig::tiny(256),
        }
    }

    /// The preset whose network `cfg` is (keypoint tokens, surface features and the noise
    /// schedule aside), if any.
    pub fn of(cfg: &ModelConfig) -> Option<Self> {
        ModelSize::ALL.into_iter().find(|size| {
            let mut preset = size.config();
            preset.keypoints = cfg.keypoints;
            preset.surface = cfg.surface;
            preset.diffusion = cfg.diffusion.clone();
            preset == *cfg
        })
    }

    /// The preset's name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            ModelSize::Default => "default",
            ModelSize::Small => "small",
            ModelSize::Tiny => "tiny",
        }
    }

    /// One line on the preset.
    pub fn help(self) -> &'static str {
        match self {
            ModelSize::Default => "About 5.0 M parameters",
            ModelSize::Small => "A small network",
            ModelSize::Tiny => "A tiny network for smoke tests (256 points)",
        }
    }
}

/// The noise schedule families (`gagrasp train --schedule`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ScheduleKind {
    /// Linear betas 1e-4 to 1e-2 (SceneDiffuser's).
    #[default]
    Linear,
    /// The cosine schedule with offset s = 0.008.
    Cosine,
}

impl ScheduleKind {
    /// Both families, in the order the command line lists them.
    pub const ALL: [ScheduleKind; 2] = [ScheduleKind::Linear, ScheduleKind::Cosine];

    /// The betas it names.
    pub fn betas(self) -> BetaSchedule {
        match self {
            ScheduleKind::Linear => DiffusionConfig::default().betas,
            ScheduleKind::Cosine => BetaSchedule::Cosine { s: 0.008 },
        }
    }

    /// The kind of `betas` (a linear schedule of any range counts as linear).
    pub fn of(betas: BetaSchedule) -> Self {
        match betas {
            BetaSchedule::Linear { .. } => ScheduleKind::Linear,
            BetaSchedule::Cosine { .. } => ScheduleKind::Cosine,
        }
    }

    /// The family's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ScheduleKind::Linear => "linear",
            ScheduleKind::Cosine => "cosine",
        }
    }

    /// One line on the family.
    pub fn help(self) -> &'static str {
        match self {
            ScheduleKind::Linear => "Linear betas 1e-4 to 1e-2 (SceneDiffuser's)",
            ScheduleKind::Cosine => "The cosine schedule with offset s = 0.008",
        }
    }
}

/// Training hyper-parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    pub seed: u64,
    /// Total optimiser updates.
    pub steps: usize,
    pub objects_per_batch: usize,
    pub grasps_per_object: usize,
    pub lr: LrSchedule,
    pub adamw: AdamWConfig,
    /// Global gradient-norm clip (0: none).
    pub clip: f64,
    pub ema_decay: f64,
    /// Updates between checkpoints (0: only at the end).
    pub checkpoint_every: usize,
    /// The loss on the predicted clean grasp ([`crate::clean_loss`]); `None`: epsilon only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clean_loss: Option<CleanLossConfig>,
}

impl TrainConfig {
    /// Defaults for `steps` updates: 4 objects x 16 grasps, peak lr 3e-4 after a warm-up of 5 %
    /// (at most 500 updates), cosine to 5 %, clip 1, EMA 0.999, a checkpoint every 500 updates.
    pub fn new(seed: u64, steps: usize) -> Self {
        Self {
            seed,
            steps,
            objects_per_batch: 4,
            grasps_per_object: 16,
            lr: LrSchedule {
                peak: 3e-4,
                warmup: (steps / 20).clamp(1, 500),
                total: steps,
                min_ratio: 0.05,
            },
            adamw: AdamWConfig::default(),
            clip: 1.0,
            ema_decay: 0.999,
            checkpoint_every: 500,
            clean_loss: None,
        }
    }

    /// Refuses an empty run, a learning rate that is not positive and finite, a negative clip
    /// or an EMA decay outside [0, 1) (every trainer, GAGrasp's and the baselines', checks it).
    pub fn validate(&self) -> Result<()> {
        if self.steps == 0 || self.objects_per_batch == 0 || self.grasps_per_object == 0 {
            return Err(ModelError::config(
                "training config",
                "steps, objects_per_batch and grasps_per_object must be positive",
            ));
        }
        if !(self.lr.peak > 0.0 && self.lr.peak.is_finite()) || self.clip < 0.0 {
            return Err(ModelError::config(
                "training config",
                format!("lr {} / clip {} out of range", self.lr.peak, self.clip),
            ));
        }
        if let Some(c) = &self.clean_loss {
            c.validate()?;
        }
        if !(0.0..1.0).contains(&self.ema_decay) {
            return Err(ModelError::config(
                "training config",
                format!("ema_decay {} must be in [0, 1)", self.ema_decay),
            ));
        }
        Ok(())
    }
}
