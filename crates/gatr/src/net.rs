//! `Gatr`: the network of the GATr reference code (`gatr/nets/gatr.py`): `EquiLinear` in, `N`
//! blocks, `EquiLinear` out, with
//! the join reference computed once from the raw input multivectors. Optional symmetry breaking
//! ([`crate::chirality`]) appends the pseudoscalar channel before the input layer.
//!
//! Parameter prefixes: `linear_in`, `blocks.{i}`, `linear_out`. [`GatrInput`] is the front that
//! GAGrasp's object encoder and grasp decoder share with it.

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

/// The front of every GATr network: the join reference computed from the raw input
/// multivectors, the optional pseudoscalar channel ([`crate::chirality`]), and the equivariant input
/// layer to the hidden width (parameter prefix `linear_in`).
#[derive(Clone, Debug)]
pub struct GatrInput {
    linear_in: EquiLinear,
    symmetry_breaking: bool,
}

impl GatrInput {
    /// From `in_mv` multivector and `in_s` scalar input channels to `cfg`'s width;
    /// `symmetry_breaking` adds the pseudoscalar input channel.
    pub fn new(
        vb: VarBuilder,
        cfg: GatrConfig,
        in_mv: usize,
        in_s: usize,
        symmetry_breaking: bool,
    ) -> Result<Self> {
        let linear_in = EquiLinear::new(
            vb.pp("linear_in"),
            LinearDims {
                in_mv: in_mv + usize::from(symmetry_breaking),
                out_mv: cfg.mv_channels,
                in_s,
                out_s: cfg.s_channels,
            },
            LinearInit::Default,
        )?;
        Ok(Self {
            linear_in,
            symmetry_breaking,
        })
    }

    /// `mv [..., in_mv, 16]`, `s [..., in_s]` (absent iff `in_s == 0`) to the hidden
    /// `(mv, s)` and the join reference of the raw input.
    pub fn forward(&self, mv: &Tensor, s: Option<&Tensor>) -> Result<(Tensor, Tensor, Tensor)> {
        let reference = data_reference(mv)?;
        let input = if self.symmetry_breaking {
            append_pseudoscalar(mv)?
        } else {
            mv.clone()
        };
        let (x, hs) = self.linear_in.forward(&input, s)?;
        let hs =
            hs.ok_or_else(|| candle_core::Error::Msg("GATr input: no hidden scalars".into()))?;
        Ok((x, hs, reference))
    }
}

/// A stack of GATr blocks between equivariant input and output layers.
#[derive(Clone, Debug)]
pub struct Gatr {
    dims: NetDims,
    input: GatrInput,
    blocks: Vec<GatrBlock>,
    linear_out: EquiLinear,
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
        let input = GatrInput::new(vb.clone(), cfg, dims.in_mv, dims.in_s, symmetry_breaking)?;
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
            input,
            blocks,
            linear_out,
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
        let (mut x, mut hs, reference) = self.input.forward(mv, s)?;
        for block in &self.blocks {
            (x, hs) = block.forward(&x, &hs, &reference)?;
        }
        self.linear_out.forward(&x, Some(&hs))
    }
}
