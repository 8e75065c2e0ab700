//! `EquiLinear`: GATr's equivariant linear layer on multivector and scalar channels
//! (GATr reference code: `gatr/layers/linear.py`).
//!
//! `out_mv[y] = sum_x sum_a w[y, x, a] B_a(x_mv[x])`, `out_mv[y][0] += s2mvs(s)[y]` (or `+= bias[y]`
//! without scalar inputs), `out_s = mvs2s(x_mv[.., 0]) + s2s(s)`. Scalars meet multivectors only
//! through the scalar component, and the bias lives only there, so the layer is
//! Pin(3,0,1)-equivariant. The 9 maps run as one sparse custom op ([`crate::ops::linear`]).
//!
//! Parameters (GATr's names): `weight [out_mv, in_mv, 9]`, `bias [out_mv, 1]` (no scalar inputs),
//! `s2mvs.weight [out_mv, in_s]`, `s2mvs.bias [out_mv]`, `mvs2s.weight [out_s, in_mv]`,
//! `mvs2s.bias [out_s]`, `s2s.weight [out_s, in_s]`.
//!
//! Initialisation (GATr reference code: `gatr/layers/linear.py`, initialisation): `weight[.., a]`
//! is stored divided by GATr's per-map factor
//! `f_a` (times `1/sqrt(2)` for map 0 with scalar inputs) and multiplied back in the forward pass,
//! so one uniform draw `U(+-mv_factor / sqrt(in_mv))` gives GATr's per-map bounds. To load a GATr
//! checkpoint, divide its `weight[.., a]` by that factor ([`EquiLinear::map_factors`]).

use crate::ops::linear::{equi_linear_expanded, expansion};
use crate::shape::{check_scalars, mv_lead, same_dtype};
use candle_core::{Result, Tensor, D};
use candle_nn::{Init, VarBuilder};

/// Channel counts of an [`EquiLinear`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LinearDims {
    /// Input multivector channels (> 0).
    pub in_mv: usize,
    /// Output multivector channels (> 0).
    pub out_mv: usize,
    /// Input scalar channels (0: none).
    pub in_s: usize,
    /// Output scalar channels (0: none).
    pub out_s: usize,
}

/// GATr's initialisation schemes (GATr reference code: `gatr/layers/linear.py`, initialisation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinearInit {
    /// Output variance about 1/3 per component for unit-variance inputs.
    Default,
    /// Ten times smaller bounds (attention output projections).
    Small,
    /// Output about `1 + noise` on the scalar component (needs scalar inputs).
    UnitScalar,
    /// Like `UnitScalar` with larger noise (the right operand of the geometric product).
    AlmostUnitScalar,
}

impl LinearInit {
    /// `(mv_factor, s_factor, centre of the s2mvs bias)`.
    fn factors(self) -> (f64, f64, f64) {
        match self {
            LinearInit::Default => (1.0, 1.0, 0.0),
            LinearInit::Small => (0.1, 0.1, 0.0),
            LinearInit::UnitScalar => (0.1, 1.0, 1.0),
            LinearInit::AlmostUnitScalar => (0.5, 1.0, 1.0),
        }
    }
}

/// GATr's per-map init factors `f_a` (GATr reference code: `gatr/layers/linear.py`).
const MAP_INIT: [f64; 9] = [1.0, 4.0, 6.0, 2.0, 0.5, 0.5, 1.5, 1.5, 0.5];

/// The equivariant linear layer.
#[derive(Clone, Debug)]
pub struct EquiLinear {
    dims: LinearDims,
    weight: Tensor,
    bias: Option<Tensor>,
    s2mvs: Option<(Tensor, Tensor)>,
    mvs2s: Option<(Tensor, Tensor)>,
    s2s: Option<Tensor>,
    /// `diag(f) M`: the per-map factors times the `[9, 32]` lane expansion.
    expand: Tensor,
}

const LAYER: &str = "EquiLinear";

impl EquiLinear {
    /// Builds the layer from `vb` (creating parameters with GATr's initialisation `init`).
    pub fn new(vb: VarBuilder, dims: LinearDims, init: LinearInit) -> Result<Self> {
        if dims.in_mv == 0 || dims.out_mv == 0 {
            candle_core::bail!(
                "{LAYER}: multivector channel counts must be positive, got {dims:?}"
            );
        }
        let (mvf, sf, centre) = init.factors();
        if centre != 0.0 && dims.in_s == 0 {
            candle_core::bail!(
                "{LAYER}: initialisation {init:?} needs scalar inputs, got {dims:?}"
            );
        }
        let uni = |b: f64| Init::Uniform { lo: -b, up: b };
        let weight = vb.get_with_hints(
            (dims.out_mv, dims.in_mv, 9),
            "weight",
            uni(mvf / (dims.in_mv as f64).sqrt()),
        )?;
        let (bias, s2mvs) = if dims.in_s == 0 {
            (
                Some(vb.get_with_hints((dims.out_mv, 1), "bias", Init::Const(0.0))?),
                None,
            )
        } else {
            let w = vb.get_with_hints(
                (dims.out_mv, dims.in_s),
                "s2mvs.weight",
                uni(mvf / (dims.in_s as f64).sqrt() / 2f64.sqrt()),
            )?;
            let b0 = 1.0 / ((dims.in_s + dims.in_mv) as f64).sqrt();
            let b = vb.get_with_hints(
                dims.out_mv,
                "s2mvs.bias",
                Init::Uniform {
                    lo: centre - b0,
                    up: centre + b0,
                },
            )?;
            (None, Some((w, b)))
        };
        let (mvs2s, s2s) = if dims.out_s == 0 {
            (None, None)
        } else {
            let parts = if dims.in_s > 0 { 2f64.sqrt() } else { 1.0 };
            let w = vb.get_with_hints(
                (dims.out_s, dims.in_mv),
                "mvs2s.weight",
                uni(sf / (dims.in_mv as f64).sqrt() / parts),
            )?;
            let fan = dims.in_mv + dims.in_s;
            let b = vb.get_with_hints(dims.out_s, "mvs2s.bias", uni(sf / (fan as f64).sqrt()))?;
            let s2s = if dims.in_s > 0 {
                Some(vb.get_with_hints(
                    (dims.out_s, dims.in_s),
                    "s2s.weight",
                    uni(sf / (dims.in_s as f64).sqrt() / parts),
                )?)
            } else {
                None
            };
            (Some((w, b)), s2s)
        };
        let factors =
            Tensor::new(&Self::map_factors(dims.in_s > 0), vb.device())?.to_dtype(vb.dtype())?;
        let expand = expansion(vb.dtype(), vb.device())?.broadcast_mul(&factors.unsqueeze(1)?)?;
        Ok(Self {
            dims,
            weight,
            bias,
            s2mvs,
            mvs2s,
            s2s,
            expand,
        })
    }

    /// The factor each map's stored weight is multiplied by in the forward pass:
    /// `sqrt(f_a)` (GATr reference code: `gatr/layers/linear.py`), with map 0 divided by `sqrt(2)`
    /// when the layer has
    /// scalar inputs.
    pub fn map_factors(has_scalar_inputs: bool) -> [f64; 9] {
        let mut f = MAP_INIT.map(f64::sqrt);
        if has_scalar_inputs {
            f[0] /= 2f64.sqrt();
        }
        f
    }

    /// The channel counts.
    pub fn dims(&self) -> LinearDims {
        self.dims
    }

    /// Applies the layer to `mv [..., in_mv, 16]` and scalars `s [..., in_s]` (absent iff
    /// `in_s == 0`). Returns `mv [..., out_mv, 16]` and scalars `[..., out_s]` (`None` iff
    /// `out_s == 0`).
    pub fn forward(&self, mv: &Tensor, s: Option<&Tensor>) -> Result<(Tensor, Option<Tensor>)> {
        let out = Self::forward_mv(&[self], mv, s)?;
        let s_out = self.scalars_out(mv, s)?;
        Ok((out, s_out))
    }

    /// The multivector outputs of several layers with the same inputs, concatenated along the
    /// channel axis in one sparse op (their scalar outputs are ignored).
    pub fn forward_mv(layers: &[&EquiLinear], mv: &Tensor, s: Option<&Tensor>) -> Result<Tensor> {
        let first = layers
            .first()
            .ok_or_else(|| candle_core::Error::Msg(format!("{LAYER}: no layers")))?;
        let d = first.dims;
        if layers
            .iter()
            .any(|l| l.dims.in_mv != d.in_mv || l.dims.in_s != d.in_s)
        {
            candle_core::bail!("{LAYER}: fused layers must share their input channel counts");
        }
        let lead = mv_lead(LAYER, mv, d.in_mv)?.to_vec();
        check_scalars(LAYER, s, &lead, d.in_s)?;
        same_dtype(LAYER, mv, &first.weight)?;
        let tokens: usize = lead.iter().product();
        let cat = |what: &str, f: &dyn Fn(&EquiLinear) -> Option<Tensor>| -> Result<Tensor> {
            let parts = layers
                .iter()
                .map(|l| {
                    f(l).ok_or_else(|| {
                        candle_core::Error::Msg(format!("{LAYER}: a fused layer lacks {what}"))
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            Tensor::cat(&parts, 0)
        };
        let weight = cat("weight", &|l| Some(l.weight.clone()))?;
        let out_mv = weight.dim(0)?;
        let de = weight
            .reshape((out_mv * d.in_mv, 9))?
            .matmul(&first.expand)?
            .reshape((out_mv, d.in_mv, crate::ops::linear::LANES))?;
        let add0 = match s {
            Some(s) => {
                same_dtype(LAYER, mv, s)?;
                let w = cat("s2mvs.weight", &|l| l.s2mvs.as_ref().map(|p| p.0.clone()))?;
                let b = cat("s2mvs.bias", &|l| l.s2mvs.as_ref().map(|p| p.1.clone()))?;
                s.reshape((tokens, d.in_s))?
                    .matmul(&w.t()?)?
                    .broadcast_add(&b)?
            }
            None => {
                let b = cat("bias", &|l| l.bias.clone())?;
                b.reshape((1, out_mv))?.broadcast_as((tokens, out_mv))?
            }
        };
        let x = mv.reshape((tokens, d.in_mv, 16))?;
        let y = equi_linear_expanded(&x, &de, &add0)?;
        let mut shape = lead;
        shape.extend([out_mv, 16]);
        y.reshape(shape)
    }

    fn scalars_out(&self, mv: &Tensor, s: Option<&Tensor>) -> Result<Option<Tensor>> {
        let Some((w, b)) = &self.mvs2s else {
            return Ok(None);
        };
        let lead = &mv.dims()[..mv.rank() - 2];
        let tokens: usize = lead.iter().product();
        let mv0 = mv
            .narrow(D::Minus1, 0, 1)?
            .reshape((tokens, self.dims.in_mv))?;
        let mut out = mv0.matmul(&w.t()?)?.broadcast_add(b)?;
        if let (Some(s), Some(w)) = (s, &self.s2s) {
            out = (out + s.reshape((tokens, self.dims.in_s))?.matmul(&w.t()?)?)?;
        }
        let mut shape = lead.to_vec();
        shape.push(self.dims.out_s);
        Ok(Some(out.reshape(shape)?))
    }
}
