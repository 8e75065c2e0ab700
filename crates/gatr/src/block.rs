//! The pre-norm blocks (GATr reference code: `gatr/layers/gatr_block.py`):
//!
//! `GatrBlock`: `x += SelfAttention(LN(x))`, `x += GeoMlp(LN(x), ref)`.
//! `CrossAttentionBlock`: `x += CrossAttention(LN(x), LN(kv))`, `x += GeoMlp(LN(x), ref)`.
//!
//! Residuals act on multivectors and scalars alike; the norm has no parameters. Parameter
//! prefixes: `attention`, `mlp`.

use crate::attention::{CrossAttention, SelfAttention};
use crate::config::GatrConfig;
use crate::mlp::GeoMlp;
use crate::norm::EquiLayerNorm;
use candle_core::{Result, Tensor};
use candle_nn::VarBuilder;

fn normed(norm: &EquiLayerNorm, mv: &Tensor, s: &Tensor) -> Result<(Tensor, Tensor)> {
    let (mv, s) = norm.forward(mv, Some(s))?;
    let s =
        s.ok_or_else(|| candle_core::Error::Msg("block: the norm dropped the scalars".into()))?;
    Ok((mv, s))
}

/// A GATr block with self-attention.
#[derive(Clone, Debug)]
pub struct GatrBlock {
    norm: EquiLayerNorm,
    attention: SelfAttention,
    mlp: GeoMlp,
}

impl GatrBlock {
    /// A block on the residual stream of `cfg`.
    pub fn new(vb: VarBuilder, cfg: GatrConfig) -> Result<Self> {
        Ok(Self {
            norm: EquiLayerNorm::default(),
            attention: SelfAttention::new(vb.pp("attention"), cfg)?,
            mlp: GeoMlp::new(vb.pp("mlp"), cfg)?,
        })
    }

    /// `(mv [B, N, C, 16], s [B, N, S])` to the same shapes; `reference [B, 1, 1, 16]`.
    pub fn forward(&self, mv: &Tensor, s: &Tensor, reference: &Tensor) -> Result<(Tensor, Tensor)> {
        let (h, hs) = normed(&self.norm, mv, s)?;
        let (h, hs) = self.attention.forward(&h, &hs)?;
        let (mv, s) = ((mv + h)?, (s + hs)?);
        let (h, hs) = normed(&self.norm, &mv, &s)?;
        let (h, hs) = self.mlp.forward(&h, &hs, reference)?;
        Ok(((mv + h)?, (s + hs)?))
    }
}

/// A block whose attention queries another token set (e.g. grasp tokens over object tokens).
#[derive(Clone, Debug)]
pub struct CrossAttentionBlock {
    norm: EquiLayerNorm,
    attention: CrossAttention,
    mlp: GeoMlp,
}

impl CrossAttentionBlock {
    /// A block on the residual stream of `cfg`, attending to tokens with `kv_mv`, `kv_s` channels.
    pub fn new(vb: VarBuilder, cfg: GatrConfig, kv_mv: usize, kv_s: usize) -> Result<Self> {
        Ok(Self {
            norm: EquiLayerNorm::default(),
            attention: CrossAttention::new(vb.pp("attention"), cfg, kv_mv, kv_s)?,
            mlp: GeoMlp::new(vb.pp("mlp"), cfg)?,
        })
    }

    /// Queries `(mv [B, Nq, C, 16], s [B, Nq, S])`, keys `(kv_mv [Bk, Nk, Ck, 16], kv_s)` with
    /// `Bk` = `B` or 1, `reference [B, 1, 1, 16]`; returns the queries' new state.
    pub fn forward(
        &self,
        mv: &Tensor,
        s: &Tensor,
        kv_mv: &Tensor,
        kv_s: &Tensor,
        reference: &Tensor,
    ) -> Result<(Tensor, Tensor)> {
        let (h, hs) = normed(&self.norm, mv, s)?;
        let (kv, kvs) = normed(&self.norm, kv_mv, kv_s)?;
        let (h, hs) = self.attention.forward(&h, &hs, &kv, &kvs)?;
        let (mv, s) = ((mv + h)?, (s + hs)?);
        let (h, hs) = normed(&self.norm, &mv, &s)?;
        let (h, hs) = self.mlp.forward(&h, &hs, reference)?;
        Ok(((mv + h)?, (s + hs)?))
    }
}
