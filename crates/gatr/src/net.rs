//! `Gatr`: the network of the GATr reference code (`gatr/nets/gatr.py`): `EquiLinear` in, `N`
//! blocks, `EquiLinear` out, with
//! the join reference computed once from the raw input multivectors. Optional symmetry breaking
//! ([`crate::chirality`]) appends the pseudoscalar channel before the input layer.
//!
//! Parameter prefixes: `linear_in`, `blocks.{i}`, `linear_out`.

use crate::block::GatrBlock;
use crate::chirality::append_pseudoscalar;
use crate::config::GatrConfig;
use crate::linear::{EquiLinear, LinearDims, LinearInit};
use crate::reference::data_reference;
use candle_core::{Result, Tensor};
use candle_nn::VarBuilder;

/// Input and output channel counts of a [`Gatr`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NetDims {
    /// Input multivector channels.
    pub in_mv: usize,
    /// Input scalar channels (0: none).
    pub in_s: usize,
    /// Output multivector channels.
    pub out_mv: usize,
    /// Output scalar channels (0: none).
    pub out_s: usize,
}

/// A stack of GATr blocks between equivariant input and output layers.
#[derive(Clone, Debug)]
pub struct Gatr {
    dims: NetDims,
    linear_in: EquiLinear,
    blocks: Vec<GatrBlock>,
    linear_out: EquiLinear,
    symmetry_breaking: bool,
}

impl Gatr {
    /// `blocks` blocks of width `cfg`; `symmetry_breaking` adds the pseudoscalar input channel.
    pub fn new(
        vb: VarBuilder,
        cfg: GatrConfig,
        dims: NetDims,
        blocks: usize,
        symmetry_breaking: bool,
    ) -> Result<Self> {
        cfg.check("Gatr")?;
        let extra = usize::from(symmetry_breaking);
        let linear_in = EquiLinear::new(
            vb.pp("linear_in"),
            LinearDims {
                in_mv: dims.in_mv + extra,
                out_mv: cfg.mv_channels,
                in_s: dims.in_s,
                out_s: cfg.s_channels,
            },
            LinearInit::Default,
        )?;
        let blocks = (0..blocks)
            .map(|i| GatrBlock::new(vb.pp(format!("blocks.{i}")), cfg))
            .collect::<Result<Vec<_>>>()?;
        let linear_out = EquiLinear::new(
            vb.pp("linear_out"),
            LinearDims {
                in_mv: cfg.mv_channels,
                out_mv: dims.out_mv,
                in_s: cfg.s_channels,
                out_s: dims.out_s,
            },
            LinearInit::Default,
        )?;
        Ok(Self {
            dims,
            linear_in,
            blocks,
            linear_out,
            symmetry_breaking,
        })
    }

    /// `mv [B, N, in_mv, 16]`, `s [B, N, in_s]` (absent iff `in_s == 0`) to
    /// `mv [B, N, out_mv, 16]`, `s [B, N, out_s]` (absent iff `out_s == 0`).
    pub fn forward(&self, mv: &Tensor, s: Option<&Tensor>) -> Result<(Tensor, Option<Tensor>)> {
        if mv.rank() != 4 {
            candle_core::bail!(
                "Gatr: multivectors must be [batch, tokens, {}, 16], got {:?}",
                self.dims.in_mv,
                mv.dims()
            );
        }
        crate::shape::mv_lead("Gatr", mv, self.dims.in_mv)?;
        let reference = data_reference(mv)?;
        let input = if self.symmetry_breaking {
            append_pseudoscalar(mv)?
        } else {
            mv.clone()
        };
        let (mut x, hs) = self.linear_in.forward(&input, s)?;
        let mut hs = hs.ok_or_else(|| candle_core::Error::Msg("Gatr: no hidden scalars".into()))?;
        for block in &self.blocks {
            (x, hs) = block.forward(&x, &hs, &reference)?;
        }
        self.linear_out.forward(&x, Some(&hs))
    }
}
