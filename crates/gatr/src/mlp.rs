//! `GeoMlp` (GATr reference code: `gatr/layers/mlp/mlp.py`): `GeometricBilinear(C -> 2C, S -> 2S)`,
//! gated GELU,
//! `EquiLinear(2C -> C, 2S -> S)`. Parameter prefixes: `bilinear`, `linear`.

use crate::bilinear::{BilinearDims, GeometricBilinear};
use crate::config::GatrConfig;
use crate::linear::{EquiLinear, LinearDims, LinearInit};
use crate::nonlinearity::gated_gelu;
use candle_core::{Result, Tensor};
use candle_nn::VarBuilder;

/// The geometric MLP of a block.
#[derive(Clone, Debug)]
pub struct GeoMlp {
    bilinear: GeometricBilinear,
    linear: EquiLinear,
}

impl GeoMlp {
    /// The MLP on the residual stream of `cfg`.
    pub fn new(vb: VarBuilder, cfg: GatrConfig) -> Result<Self> {
        cfg.check("GeoMlp")?;
        let (c, s) = (cfg.mv_channels, cfg.s_channels);
        Ok(Self {
            bilinear: GeometricBilinear::new(
                vb.pp("bilinear"),
                BilinearDims {
                    in_mv: c,
                    out_mv: 2 * c,
                    hidden_mv: 2 * c,
                    in_s: s,
                    out_s: 2 * s,
                },
            )?,
            linear: EquiLinear::new(
                vb.pp("linear"),
                LinearDims {
                    in_mv: 2 * c,
                    out_mv: c,
                    in_s: 2 * s,
                    out_s: s,
                },
                LinearInit::Default,
            )?,
        })
    }

    /// `(mv [..., C, 16], s [..., S])` with the join reference to the same shapes.
    pub fn forward(&self, mv: &Tensor, s: &Tensor, reference: &Tensor) -> Result<(Tensor, Tensor)> {
        let (h, hs) = self.bilinear.forward(mv, s, reference)?;
        let (h, hs) = gated_gelu(&h, hs.as_ref())?;
        let (out, out_s) = self.linear.forward(&h, hs.as_ref())?;
        let out_s =
            out_s.ok_or_else(|| candle_core::Error::Msg("GeoMlp: no output scalars".into()))?;
        Ok((out, out_s))
    }
}
