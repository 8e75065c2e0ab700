//! `GeometricBilinear`: GATr's first MLP layer (GATr reference code:
//! `gatr/layers/mlp/geometric_bilinears.py`).
//!
//! Four projections of the input, `l, r, jl, jr = EquiLinear_{left, right, join_left, join_right}
//! (x, s)` (each `in_mv -> hidden_mv / 2`, computed in one fused sparse op), then
//! `gp = l r` (channel-wise geometric product) and `jn = ref[e123] J(J(jl) ^ J(jr))` (channel-wise
//! equivariant join), and `EquiLinear_out(concat[gp, jn], s)`. Both products are sparse custom ops
//! with hand-written backward passes ([`crate::ops::bilinear`]).
//!
//! Parameter prefixes: `linear_left`, `linear_right`, `linear_join_left`, `linear_join_right`,
//! `linear_out`.

use crate::linear::{EquiLinear, LinearDims, LinearInit};
use crate::ops::bilinear::{geometric_product, join_kernel};
use crate::reference::join_factor;
use candle_core::{Result, Tensor, D};
use candle_nn::VarBuilder;

/// Channel counts of a [`GeometricBilinear`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BilinearDims {
    /// Input multivector channels.
    pub in_mv: usize,
    /// Output multivector channels.
    pub out_mv: usize,
    /// Channels entering the products (even: half geometric product, half join).
    pub hidden_mv: usize,
    /// Input scalar channels (> 0).
    pub in_s: usize,
    /// Output scalar channels.
    pub out_s: usize,
}

/// The geometric bilinear layer.
#[derive(Clone, Debug)]
pub struct GeometricBilinear {
    left: EquiLinear,
    right: EquiLinear,
    join_left: EquiLinear,
    join_right: EquiLinear,
    out: EquiLinear,
}

impl GeometricBilinear {
    /// Builds the layer (right operand initialised near the unit scalar, as GATr does).
    pub fn new(vb: VarBuilder, d: BilinearDims) -> Result<Self> {
        if d.hidden_mv == 0 || !d.hidden_mv.is_multiple_of(2) || d.in_s == 0 {
            candle_core::bail!("GeometricBilinear: hidden_mv must be even and positive and in_s positive, got {d:?}");
        }
        let proj = LinearDims {
            in_mv: d.in_mv,
            out_mv: d.hidden_mv / 2,
            in_s: d.in_s,
            out_s: 0,
        };
        Ok(Self {
            left: EquiLinear::new(vb.pp("linear_left"), proj, LinearInit::Default)?,
            right: EquiLinear::new(vb.pp("linear_right"), proj, LinearInit::AlmostUnitScalar)?,
            join_left: EquiLinear::new(vb.pp("linear_join_left"), proj, LinearInit::Default)?,
            join_right: EquiLinear::new(vb.pp("linear_join_right"), proj, LinearInit::Default)?,
            out: EquiLinear::new(
                vb.pp("linear_out"),
                LinearDims {
                    in_mv: d.hidden_mv,
                    out_mv: d.out_mv,
                    in_s: d.in_s,
                    out_s: d.out_s,
                },
                LinearInit::Default,
            )?,
        })
    }

    /// `mv [..., in_mv, 16]`, `s [..., in_s]`, `reference [batch, 1, ..., 1, 16]` (broadcastable
    /// to `mv`) to `mv [..., out_mv, 16]`, `s [..., out_s]`.
    pub fn forward(
        &self,
        mv: &Tensor,
        s: &Tensor,
        reference: &Tensor,
    ) -> Result<(Tensor, Option<Tensor>)> {
        if reference.rank() != mv.rank() || reference.dims().last() != Some(&16) {
            candle_core::bail!(
                "GeometricBilinear: reference {:?} must have the rank of the multivectors {:?} and 16 components",
                reference.dims(),
                mv.dims()
            );
        }
        let h = self.left.dims().out_mv;
        let proj = EquiLinear::forward_mv(
            &[&self.left, &self.right, &self.join_left, &self.join_right],
            mv,
            Some(s),
        )?;
        let part = |i: usize| proj.narrow(D::Minus2, i * h, h);
        let gp = geometric_product(&part(0)?, &part(1)?)?;
        let jn = join_kernel(&part(2)?, &part(3)?)?.broadcast_mul(&join_factor(reference)?)?;
        self.out
            .forward(&Tensor::cat(&[gp, jn], D::Minus2)?, Some(s))
    }
}
