//! `ObjectEncoder`: the object point cloud as GATr tokens (paper Fig. 2, left), run once per
//! object and shared by every grasp of that object.
//!
//! Points `P(p_i)` (normalised centroid frame) plus the pseudoscalar channel -> `EquiLinear` ->
//! a point-wise residual `GeoMlp` at full resolution (attention over 2048 tokens would dominate
//! the cost) -> per stage: FPS + kNN max-pool down-sampling (2048 -> 512 -> 128) and GATr
//! self-attention blocks. FPS starts from the point farthest from the centroid, so the token set
//! is equivariant too.

use crate::config::ModelConfig;
use crate::error::{ModelError, Result};
use candle_core::{DType, Device, Tensor};
use candle_nn::VarBuilder;
use gatr::downsample::{downsample, DownsampleConfig, FpsStart};
use gatr::{EquiLayerNorm, GatrBlock, GatrConfig, GatrInput, GeoMlp};
use pga::embed;

/// The encoded object: `mv [1, M, C, 16]`, `s [1, M, S]`.
#[derive(Clone, Debug)]
pub struct ObjectTokens {
    pub mv: Tensor,
    pub s: Tensor,
    /// The normalised cloud the tokens were computed from (for the surface features).
    pub cloud: Vec<[f32; 3]>,
}

/// One down-sampling stage and its blocks.
#[derive(Clone, Debug)]
struct Stage {
    pool: DownsampleConfig,
    blocks: Vec<GatrBlock>,
}

/// The object encoder.
#[derive(Clone, Debug)]
pub struct ObjectEncoder {
    input: GatrInput,
    norm: EquiLayerNorm,
    mlp: GeoMlp,
    stages: Vec<Stage>,
}

impl ObjectEncoder {
    /// Parameters under `vb` (prefixes `linear_in`, `mlp`, `stages.{i}.blocks.{j}`).
    pub fn new(vb: VarBuilder, cfg: &ModelConfig) -> Result<Self> {
        let g = GatrConfig::new(cfg.mv_channels, cfg.s_channels, cfg.heads);
        let input = GatrInput::new(vb.clone(), g, 1, 0, cfg.symmetry_breaking)?;
        let mlp = GeoMlp::new(vb.pp("mlp"), g)?;
        let stages = cfg
            .encoder_samples
            .iter()
            .zip(&cfg.encoder_blocks)
            .enumerate()
            .map(|(i, (&samples, &n))| {
                let blocks = (0..n)
                    .map(|j| GatrBlock::new(vb.pp(format!("stages.{i}.blocks.{j}")), g))
                    .collect::<candle_core::Result<Vec<_>>>()?;
                Ok(Stage {
                    pool: DownsampleConfig {
                        samples,
                        neighbours: cfg.encoder_neighbours,
                        start: FpsStart::FarthestFromCentroid,
                    },
                    blocks,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            input,
            norm: EquiLayerNorm::default(),
            mlp,
            stages,
        })
    }

    /// Encodes one cloud (normalised centroid frame).
    pub fn forward(
        &self,
        cloud: &[[f32; 3]],
        dtype: DType,
        device: &Device,
    ) -> Result<ObjectTokens> {
        let n = cloud.len();
        let first = self.stages.first().map_or(1, |s| s.pool.samples);
        if n < first {
            return Err(ModelError::shape(
                "object cloud",
                format!("at least {first} points"),
                n.to_string(),
            ));
        }
        if cloud.iter().flatten().any(|v| !v.is_finite()) {
            return Err(ModelError::NonFinite {
                what: "object cloud".into(),
                detail: "a point coordinate".into(),
            });
        }
        let mut mv = Vec::with_capacity(n * 16);
        for p in cloud {
            mv.extend(
                embed::point(p.map(f64::from))
                    .coeffs()
                    .iter()
                    .map(|&v| v as f32),
            );
        }
        let mv = Tensor::from_vec(mv, (1, n, 1, 16), device)?.to_dtype(dtype)?;
        let mut positions = Tensor::from_vec(
            cloud.iter().flatten().copied().collect::<Vec<f32>>(),
            (1, n, 3),
            device,
        )?
        .to_dtype(dtype)?;
        let (mut x, mut s, reference) = self.input.forward(&mv, None)?;
        let (h, hs) = self.norm.forward(&x, Some(&s))?;
        let hs = hs.ok_or_else(|| ModelError::config("encoder", "the norm dropped scalars"))?;
        let (h, hs) = self.mlp.forward(&h, &hs, &reference)?;
        (x, s) = ((x + h)?, (s + hs)?);
        for stage in &self.stages {
            let pooled = downsample(&positions, &x, &s, stage.pool)?;
            (x, s, positions) = (pooled.mv, pooled.s, pooled.positions);
            for block in &stage.blocks {
                (x, s) = block.forward(&x, &s, &reference)?;
            }
        }
        Ok(ObjectTokens {
            mv: x,
            s,
            cloud: cloud.to_vec(),
        })
    }
}
