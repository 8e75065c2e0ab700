//! `GraspDenoiser`: `eps_theta(x_t, O, t)` (paper Fig. 2) = [`ObjectEncoder`] (once per object) +
//! [`GraspEmbedding`] -> `EquiLinear` -> decoder blocks (cross-attention from the grasp tokens to
//! the object tokens, then self-attention among a grasp's tokens when it has keypoint tokens) ->
//! `EquiLinear` to three multivector channels and `n` scalars on the root token.
//!
//! The noise estimate is read in an equivariant form: `eps_t`, `eps_a`,
//! `eps_b` are the vector parts (e1, e2, e3: translation-invariant, rotating) of output channels
//! 0, 1, 2, and `eps_q` the `n` invariant output scalars. For a rotation `R` applied to the cloud
//! and the grasp (translations drop out in the centroid frame), `eps_t, eps_a, eps_b -> R eps`
//! and `eps_q -> eps_q`.

use crate::config::ModelConfig;
use crate::embedding::{GraspEmbedding, GRASP_MV_CHANNELS};
use crate::encoder::{ObjectEncoder, ObjectTokens};
use crate::error::{ModelError, Result};
use crate::normalise::GraspNormaliser;
use crate::parallel::predict_in_chunks;
use candle_core::{DType, Device, Tensor, D};
use candle_nn::VarBuilder;
use gatr::{
    CrossAttentionBlock, EquiLinear, GatrBlock, GatrConfig, GatrInput, LinearDims, LinearInit,
};
use hand::HandModel;
use std::sync::Arc;

/// Output multivector channels: `eps_t`, `eps_a`, `eps_b`.
const OUT_MV: usize = 3;

/// One decoder block.
#[derive(Clone, Debug)]
struct DecoderBlock {
    cross: CrossAttentionBlock,
    own: Option<GatrBlock>,
}

/// The epsilon network.
#[derive(Clone, Debug)]
pub struct GraspDenoiser {
    cfg: ModelConfig,
    encoder: ObjectEncoder,
    embedding: GraspEmbedding,
    input: GatrInput,
    blocks: Vec<DecoderBlock>,
    linear_out: EquiLinear,
    dtype: DType,
    device: Device,
}

impl GraspDenoiser {
    /// Builds the network under `vb` (prefixes `encoder`, `decoder.linear_in`,
    /// `decoder.blocks.{i}.{cross,self}`, `decoder.linear_out`). `hand` is needed only with
    /// keypoint tokens.
    pub fn new(
        vb: VarBuilder,
        cfg: &ModelConfig,
        normaliser: &GraspNormaliser,
        hand: Option<Arc<HandModel>>,
    ) -> Result<Self> {
        cfg.validate()?;
        if normaliser.joints() != cfg.joints {
            return Err(ModelError::config(
                "model",
                format!(
                    "the normaliser has {} joints, the config {}",
                    normaliser.joints(),
                    cfg.joints
                ),
            ));
        }
        let keypoints = if cfg.keypoints {
            let hand = hand.ok_or_else(|| {
                ModelError::config("model", "keypoint tokens need the hand model")
            })?;
            Some((hand, normaliser.clone()))
        } else {
            None
        };
        let embedding = GraspEmbedding::new(
            cfg.joints,
            cfg.time_dim,
            cfg.diffusion.steps,
            keypoints,
            cfg.surface,
        )?;
        let g = GatrConfig::new(cfg.mv_channels, cfg.s_channels, cfg.heads);
        let encoder = ObjectEncoder::new(vb.pp("encoder"), cfg)?;
        let dec = vb.pp("decoder");
        let input = GatrInput::new(
            dec.clone(),
            g,
            GRASP_MV_CHANNELS,
            embedding.scalar_channels(),
            cfg.symmetry_breaking,
        )?;
        let own = embedding.tokens() > 1;
        let blocks = (0..cfg.decoder_blocks)
            .map(|i| {
                let b = dec.pp(format!("blocks.{i}"));
                Ok(DecoderBlock {
                    cross: CrossAttentionBlock::new(
                        b.pp("cross"),
                        g,
                        cfg.mv_channels,
                        cfg.s_channels,
                    )?,
                    own: if own {
                        Some(GatrBlock::new(b.pp("self"), g)?)
                    } else {
                        None
                    },
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let linear_out = EquiLinear::new(
            dec.pp("linear_out"),
            LinearDims {
                in_mv: cfg.mv_channels,
                out_mv: OUT_MV,
                in_s: cfg.s_channels,
                out_s: cfg.joints,
            },
            LinearInit::Default,
        )?;
        Ok(Self {
            cfg: cfg.clone(),
            encoder,
            embedding,
            input,
            blocks,
            linear_out,
            dtype: vb.dtype(),
            device: vb.device().clone(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &ModelConfig {
        &self.cfg
    }

    /// The grasp embedding.
    pub fn embedding(&self) -> &GraspEmbedding {
        &self.embedding
    }

    /// Encodes one object cloud (normalised centroid frame); share the result across its grasps.
    pub fn encode(&self, cloud: &[[f32; 3]]) -> Result<ObjectTokens> {
        self.encoder.forward(cloud, self.dtype, &self.device)
    }

    /// `eps_theta [B, 9 + n]` for the flat normalised noisy grasps `x [B * (9 + n)]` at steps
    /// `t [B]`, all of the object `object`.
    pub fn predict_noise(&self, object: &ObjectTokens, x: &[f32], t: &[usize]) -> Result<Tensor> {
        let tokens = self
            .embedding
            .embed(x, t, Some(&object.cloud), self.dtype, &self.device)?;
        let b = t.len();
        let (mut h, mut hs, reference) = self.input.forward(&tokens.mv, Some(&tokens.s))?;
        for block in &self.blocks {
            (h, hs) = block
                .cross
                .forward(&h, &hs, &object.mv, &object.s, &reference)?;
            if let Some(own) = &block.own {
                (h, hs) = own.forward(&h, &hs, &reference)?;
            }
        }
        let (out, out_s) = self.linear_out.forward(&h, Some(&hs))?;
        let out_s = out_s.ok_or_else(|| ModelError::config("decoder", "no output scalars"))?;
        let vectors = out
            .narrow(1, 0, 1)?
            .narrow(D::Minus1, 2, 3)?
            .reshape((b, OUT_MV * 3))?;
        let joints = out_s.narrow(1, 0, 1)?.reshape((b, self.cfg.joints))?;
        Ok(Tensor::cat(&[vectors, joints], 1)?)
    }

    /// [`GraspDenoiser::predict_noise`] for inference, as flat `f32` rows `[B * (9 + n)]`
    /// computed by [`crate::predict_in_chunks`]: the rows equal those of one whole-batch call.
    pub fn predict_noise_parallel(
        &self,
        object: &ObjectTokens,
        x: &[f32],
        t: &[usize],
    ) -> Result<Vec<f32>> {
        predict_in_chunks(x, t, |x, t| {
            Ok(self
                .predict_noise(object, x, t)?
                .to_dtype(DType::F32)?
                .flatten_all()?
                .to_vec1::<f32>()?)
        })
    }
}
