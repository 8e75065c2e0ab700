//! `EquiLayerNorm`: GATr's parameter-free equivariant layer norm (GATr reference code:
//! `gatr/layers/layer_norm.py`).
//!
//! Multivectors: `y_c = x_c / sqrt(max(mean_c <x_c, x_c>, eps))` over the channels of a token,
//! `eps = 0.01` a clamp, `<., .>` the invariant inner product (the 8 blades without e0).
//! Scalars: standard layer norm over the last axis, no affine parameters, `eps = 1e-5` added.

use crate::shape::{check_scalars, mv_lead};
use candle_core::{Result, Tensor, D};

/// GATr's multivector clamp.
pub const MV_EPS: f64 = 0.01;
/// The scalar layer norm's epsilon (torch's default).
pub const S_EPS: f64 = 1e-5;

/// The equivariant layer norm (no parameters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EquiLayerNorm {
    mv_eps: f64,
    s_eps: f64,
}

impl Default for EquiLayerNorm {
    fn default() -> Self {
        Self {
            mv_eps: MV_EPS,
            s_eps: S_EPS,
        }
    }
}

impl EquiLayerNorm {
    /// A norm with explicit epsilons (GATr: 0.01 and 1e-5).
    pub fn new(mv_eps: f64, s_eps: f64) -> Self {
        Self { mv_eps, s_eps }
    }

    /// Normalises `mv [..., C, 16]` and (if present) `s [..., S]`.
    pub fn forward(&self, mv: &Tensor, s: Option<&Tensor>) -> Result<(Tensor, Option<Tensor>)> {
        let d = mv.dims();
        if d.len() < 2 {
            candle_core::bail!("EquiLayerNorm: multivectors must be [..., C, 16], got {d:?}");
        }
        let lead = mv_lead("EquiLayerNorm", mv, d[d.len() - 2])?;
        if let Some(s) = s {
            check_scalars(
                "EquiLayerNorm",
                Some(s),
                lead,
                *s.dims().last().unwrap_or(&0),
            )?;
        }
        let mask = non_ideal_mask(mv)?;
        let mean = mv
            .sqr()?
            .broadcast_mul(&mask)?
            .sum_keepdim(D::Minus1)?
            .mean_keepdim(D::Minus2)?;
        let mv = mv.broadcast_div(&mean.maximum(self.mv_eps)?.sqrt()?)?;
        let s = s.map(|s| scalar_layer_norm(s, self.s_eps)).transpose()?;
        Ok((mv, s))
    }
}

/// `1` on the 8 blades without e0, `0` elsewhere, in `mv`'s dtype.
fn non_ideal_mask(mv: &Tensor) -> Result<Tensor> {
    let mut m = [0.0f64; 16];
    pga::blade::NON_IDEAL.iter().for_each(|&i| m[i] = 1.0);
    Tensor::new(&m, mv.device())?.to_dtype(mv.dtype())
}

/// `(s - mean) / sqrt(var + eps)` over the last axis.
fn scalar_layer_norm(s: &Tensor, eps: f64) -> Result<Tensor> {
    let centred = s.broadcast_sub(&s.mean_keepdim(D::Minus1)?)?;
    let var = centred.sqr()?.mean_keepdim(D::Minus1)?;
    centred.broadcast_div(&(var + eps)?.sqrt()?)
}
