//! Plain (non-equivariant) network layers on candle tensors, all differentiable by candle's
//! autograd (candle-nn's fused layer-norm and softmax-last-dim kernels have no backward pass, so
//! the norms here are composed of elementary ops).
//!
//! * [`Norm`]: layer norm `y = (x - mean) / sqrt(var + eps) w + b` over the last axis, or group
//!   norm (Wu & He 2018) over `groups` equal slices of it;
//! * [`Attention`]: multi-head scaled dot-product attention (Vaswani et al. 2017),
//!   `softmax(Q K^T / sqrt(d_h)) V`, with a context shared by the whole batch or one per sample;
//! * [`GegluFeedForward`]: `W_2 (a * gelu(g))`, `[a, g] = W_1 x` (Shazeer 2020);
//! * [`Mlp`]: a shared point-wise MLP, `Linear -> ReLU` per layer;
//! * [`timestep_embedding`]: the sinusoidal features of DDPM's U-Net.

use candle_core::{Module, Result, Tensor, D};
use candle_nn::{linear, linear_no_bias, Linear, VarBuilder};

/// A linear map initialised to zero (latent diffusion's `zero_module`: a residual branch that
/// starts as the identity of its block).
pub fn zero_linear(input: usize, output: usize, vb: VarBuilder) -> Result<Linear> {
    let w = vb.get_with_hints((output, input), "weight", candle_nn::Init::Const(0.0))?;
    let b = vb.get_with_hints(output, "bias", candle_nn::Init::Const(0.0))?;
    Ok(Linear::new(w, Some(b)))
}

/// Layer norm (`groups = 1`) or group norm over the last axis, with a learned affine map.
#[derive(Clone, Debug)]
pub struct Norm {
    weight: Tensor,
    bias: Tensor,
    groups: usize,
    eps: f64,
}

impl Norm {
    /// A norm over `dim` channels in `groups` groups (`groups` must divide `dim`), `eps` 1e-5.
    pub fn new(vb: VarBuilder, dim: usize, groups: usize) -> Result<Self> {
        if groups == 0 || !dim.is_multiple_of(groups) {
            candle_core::bail!("norm: {groups} groups do not divide {dim} channels");
        }
        Ok(Self {
            weight: vb.get_with_hints(dim, "weight", candle_nn::Init::Const(1.0))?,
            bias: vb.get_with_hints(dim, "bias", candle_nn::Init::Const(0.0))?,
            groups,
            eps: 1e-5,
        })
    }

    /// Normalises `x [..., dim]` per group of `dim / groups` channels.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let dims = x.dims().to_vec();
        let dim = *dims.last().unwrap_or(&0);
        let mut grouped = dims.clone();
        grouped.pop();
        grouped.extend([self.groups, dim / self.groups.max(1)]);
        let xg = x.reshape(grouped)?;
        let mean = xg.mean_keepdim(D::Minus1)?;
        let centred = xg.broadcast_sub(&mean)?;
        let var = centred.sqr()?.mean_keepdim(D::Minus1)?;
        let normed = centred.broadcast_div(&(var + self.eps)?.sqrt()?)?;
        normed
            .reshape(dims)?
            .broadcast_mul(&self.weight)?
            .broadcast_add(&self.bias)
    }
}

/// Multi-head attention: queries from `x [B, L, d_q]`, keys and values from a context
/// `[B_c, M, d_c]` with `B_c = B` (one per sample: self-attention) or `B_c = 1` (one object
/// shared by a batch of grasps); output `[B, L, d_q]`. Projections without bias, output with bias
/// (latent-diffusion's `CrossAttention`).
#[derive(Clone, Debug)]
pub struct Attention {
    to_q: Linear,
    to_k: Linear,
    to_v: Linear,
    to_out: Linear,
    heads: usize,
    head_dim: usize,
}

impl Attention {
    /// `heads` heads of `head_dim` over queries of width `query_dim` and a context of width
    /// `context_dim` (prefixes `to_q`, `to_k`, `to_v`, `to_out`).
    pub fn new(
        vb: VarBuilder,
        query_dim: usize,
        context_dim: usize,
        heads: usize,
        head_dim: usize,
    ) -> Result<Self> {
        let inner = heads * head_dim;
        Ok(Self {
            to_q: linear_no_bias(query_dim, inner, vb.pp("to_q"))?,
            to_k: linear_no_bias(context_dim, inner, vb.pp("to_k"))?,
            to_v: linear_no_bias(context_dim, inner, vb.pp("to_v"))?,
            to_out: linear(inner, query_dim, vb.pp("to_out"))?,
            heads,
            head_dim,
        })
    }

    /// `softmax(Q K^T / sqrt(d_h)) V` per head, then the output projection.
    pub fn forward(&self, x: &Tensor, context: &Tensor) -> Result<Tensor> {
        let (b, l, _) = x.dims3()?;
        let (bc, m, _) = context.dims3()?;
        if bc != b && bc != 1 {
            candle_core::bail!("attention: context batch {bc} is neither 1 nor the batch {b}");
        }
        let (h, dh) = (self.heads, self.head_dim);
        let per = b / bc;
        // queries [Bc, H, per * L, dh]: the grasps sharing one context become extra query rows
        let q = self
            .to_q
            .forward(x)?
            .reshape((bc, per, l, h, dh))?
            .permute((0, 3, 1, 2, 4))?
            .reshape((bc, h, per * l, dh))?
            .contiguous()?;
        let heads = |t: Tensor| -> Result<Tensor> {
            t.reshape((bc, m, h, dh))?.transpose(1, 2)?.contiguous()
        };
        let k = heads(self.to_k.forward(context)?)?;
        let v = heads(self.to_v.forward(context)?)?;
        let scores = (q.matmul(&k.t()?.contiguous()?)? / (dh as f64).sqrt())?;
        let att = candle_nn::ops::softmax(&scores, D::Minus1)?;
        let out = att
            .matmul(&v)?
            .reshape((bc, h, per, l, dh))?
            .permute((0, 2, 3, 1, 4))?
            .reshape((b, l, h * dh))?;
        self.to_out.forward(&out)
    }
}

/// The GEGLU feed-forward of latent diffusion: `W_2 (a * gelu(g))` with `[a, g] = W_1 x`,
/// inner width `mult * dim`.
#[derive(Clone, Debug)]
pub struct GegluFeedForward {
    proj: Linear,
    out: Linear,
}

impl GegluFeedForward {
    /// Prefixes `proj` (`dim -> 2 mult dim`) and `out` (`mult dim -> dim`).
    pub fn new(vb: VarBuilder, dim: usize, mult: usize) -> Result<Self> {
        let inner = dim * mult;
        Ok(Self {
            proj: linear(dim, 2 * inner, vb.pp("proj"))?,
            out: linear(inner, dim, vb.pp("out"))?,
        })
    }

    /// The feed-forward on `x [..., dim]` (exact, erf-based GELU).
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let h = self.proj.forward(x)?;
        let parts = h.chunk(2, D::Minus1)?;
        self.out.forward(&(&parts[0] * parts[1].gelu_erf()?)?)
    }
}

/// A point-wise MLP `Linear -> ReLU` per layer (PointNet's shared MLP without batch norm).
#[derive(Clone, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

impl Mlp {
    /// Layers `input -> widths[0] -> widths[1] -> ...` (prefixes `0`, `1`, ...).
    pub fn new(vb: VarBuilder, input: usize, widths: &[usize]) -> Result<Self> {
        let mut prev = input;
        let layers = widths
            .iter()
            .enumerate()
            .map(|(i, &w)| {
                let l = linear(prev, w, vb.pp(i.to_string()));
                prev = w;
                l
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self { layers })
    }

    /// The last layer's width.
    pub fn output(&self) -> usize {
        self.layers
            .last()
            .map_or(0, |l| l.weight().dims2().map_or(0, |(o, _)| o))
    }

    /// `ReLU(W_k ... ReLU(W_1 x))` on `x [..., input]`.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        self.layers
            .iter()
            .try_fold(x.clone(), |h, l| l.forward(&h)?.relu())
    }
}

/// DDPM's sinusoidal time features `[cos(t w_i), sin(t w_i)]`, `w_i = 10000^(-i / (dim / 2))`,
/// for the integer steps `t` (`dim` even): a `[len(t), dim]` tensor.
pub fn timestep_embedding(t: &[usize], dim: usize, device: &candle_core::Device) -> Result<Tensor> {
    let half = dim / 2;
    let mut out = Vec::with_capacity(t.len() * dim);
    for &step in t {
        let freqs = (0..half).map(|i| (-(10000f64.ln()) * i as f64 / half as f64).exp());
        let args: Vec<f64> = freqs.map(|w| step as f64 * w).collect();
        out.extend(args.iter().map(|a| a.cos() as f32));
        out.extend(args.iter().map(|a| a.sin() as f32));
    }
    Tensor::from_vec(out, (t.len(), 2 * half), device)
}
