//! GATr's geometric attention, self and cross (GATr reference code: `gatr/layers/attention/`).
//!
//! Multi-query: queries `EquiLinear(C -> H Hc, S -> H Hs)` (flat channel `c H + h`), keys and
//! values `EquiLinear(C -> Hc, S -> Hs)` shared by the heads. Per head, query `i`, key `j`:
//!
//! `logit = [sum_c sum_{m in {1, e1, e2, e3, e12, e13, e23}} q_c[m] k_c[m]
//!          + sum_c w_hc phi(q_c) . psi(k_c) + sum_t q_s[t] k_s[t]] / sqrt(12 Hc + Hs)`
//!
//! with the distance features `phi`, `psi` of the normalised trivector part (`phi . psi =
//! -|p_q - p_k|^2` for two points) and `w_hc = exp(log_weights[h, 0, c])`. This is GATr's
//! `geometric_attention` variant, the one its layers use. The values are all 16 components of
//! each channel plus the scalars; the heads merge head-major (`h Hc + c`) into
//! `EquiLinear(H Hc -> C, H Hs -> S, init small)`. The softmax-weighted sum is one fused custom op
//! ([`crate::ops::attention`]). No masks.
//!
//! Parameter names: `q_linear`, `k_linear`, `v_linear`, `out_linear`, `log_weights [H, 1, Hc]`.

use crate::config::GatrConfig;
use crate::linear::{EquiLinear, LinearDims, LinearInit};
use crate::ops::attention::attention;
use crate::shape::{check_scalars, mv_lead};
use candle_core::{Result, Tensor, D};
use candle_nn::{Init, VarBuilder};

/// The 7 inner-product components used by attention (the non-ideal blades but e123).
const IP_COMPONENTS: [u32; 7] = [0, 2, 3, 4, 8, 9, 10];

/// Distance features of `x [..., 16]`: `(phi [..., 5], psi [..., 5])` (GATr reference code:
/// `gatr/primitives/attention.py`), from the
/// trivector `t = (e012, e013, e023, e123)` normalised as `t~ = t t3 / (t3^2 + eps)`:
/// `phi = (|t~_012|^2, t~3^2, t~_012 t~3)`, `psi = (-t~3^2, -|t~_012|^2, 2 t~_012 t~3)`.
pub fn distance_features(x: &Tensor, eps: f64, query: bool) -> Result<Tensor> {
    let t = x.narrow(D::Minus1, 11, 4)?;
    let t3 = t.narrow(D::Minus1, 3, 1)?;
    let tt = t.broadcast_mul(&(&t3 / (t3.sqr()? + eps)?)?)?;
    let v = tt.narrow(D::Minus1, 0, 3)?;
    let w = tt.narrow(D::Minus1, 3, 1)?;
    let vv = v.sqr()?.sum_keepdim(D::Minus1)?;
    let ww = w.sqr()?;
    let vw = v.broadcast_mul(&w)?;
    if query {
        Tensor::cat(&[vv, ww, vw], D::Minus1)
    } else {
        Tensor::cat(&[ww.neg()?, vv.neg()?, (vw * 2.0)?], D::Minus1)
    }
}

/// The projections and the logit geometry, shared by self- and cross-attention.
#[derive(Clone, Debug)]
struct AttentionCore {
    cfg: GatrConfig,
    q: EquiLinear,
    k: EquiLinear,
    v: EquiLinear,
    out: EquiLinear,
    log_weights: Tensor,
}

impl AttentionCore {
    fn new(
        vb: VarBuilder,
        cfg: GatrConfig,
        q_in: (usize, usize),
        kv_in: (usize, usize),
        out: (usize, usize),
    ) -> Result<Self> {
        let (h, hc, hs) = (cfg.heads, cfg.head_mv, cfg.head_s);
        let dims = |(in_mv, in_s): (usize, usize), out_mv, out_s| LinearDims {
            in_mv,
            out_mv,
            in_s,
            out_s,
        };
        Ok(Self {
            cfg,
            q: EquiLinear::new(
                vb.pp("q_linear"),
                dims(q_in, h * hc, h * hs),
                LinearInit::Default,
            )?,
            k: EquiLinear::new(vb.pp("k_linear"), dims(kv_in, hc, hs), LinearInit::Default)?,
            v: EquiLinear::new(vb.pp("v_linear"), dims(kv_in, hc, hs), LinearInit::Default)?,
            out: EquiLinear::new(
                vb.pp("out_linear"),
                dims((h * hc, h * hs), out.0, out.1),
                LinearInit::Small,
            )?,
            log_weights: vb.get_with_hints((h, 1, hc), "log_weights", Init::Const(0.0))?,
        })
    }

    /// Attention of queries `(q_mv [B, Nq, Cq, 16], q_s [B, Nq, Sq])` over keys/values
    /// `(kv_mv [Bk, Nk, Ck, 16], kv_s)`, `Bk` equal to `B` or 1 (shared keys).
    fn forward(
        &self,
        layer: &str,
        q_mv: &Tensor,
        q_s: &Tensor,
        kv_mv: &Tensor,
        kv_s: &Tensor,
    ) -> Result<(Tensor, Tensor)> {
        let (h, hc, hs) = (self.cfg.heads, self.cfg.head_mv, self.cfg.head_s);
        let qd = self.q.dims();
        let kd = self.k.dims();
        let lead_q = mv_lead(layer, q_mv, qd.in_mv)?;
        let lead_k = mv_lead(layer, kv_mv, kd.in_mv)?;
        check_scalars(layer, Some(q_s), lead_q, qd.in_s)?;
        check_scalars(layer, Some(kv_s), lead_k, kd.in_s)?;
        let (&[b, nq], &[bk, nk]) = (lead_q, lead_k) else {
            candle_core::bail!(
                "{layer}: tokens must be [batch, tokens, channels, 16], got {:?} and {:?}",
                q_mv.dims(),
                kv_mv.dims()
            );
        };
        if (bk != b && bk != 1) || nk == 0 {
            candle_core::bail!("{layer}: key batch {bk} must equal the query batch {b} or be 1, with keys present ({nk})");
        }
        let (qm, qs) = self.q.forward(q_mv, Some(q_s))?;
        let qs = qs.ok_or_else(|| candle_core::Error::Msg(format!("{layer}: no query scalars")))?;
        let (km, ks) = self.k.forward(kv_mv, Some(kv_s))?;
        let ks = ks.ok_or_else(|| candle_core::Error::Msg(format!("{layer}: no key scalars")))?;
        let (vm, vs) = self.v.forward(kv_mv, Some(kv_s))?;
        let vs = vs.ok_or_else(|| candle_core::Error::Msg(format!("{layer}: no value scalars")))?;
        let eps = self.cfg.attention_eps;
        let idx = Tensor::new(&IP_COMPONENTS, q_mv.device())?;
        // Queries: [B, Nq, Hc, H, 16] (flat c H + h) -> [B, H, Nq, Hc, 16].
        let qm = qm.reshape((b, nq, hc, h, 16))?.permute((0, 3, 1, 2, 4))?;
        let w = self.log_weights.exp()?.reshape((1, h, 1, hc, 1))?;
        let q_feat = Tensor::cat(
            &[
                qm.contiguous()?.index_select(&idx, 4)?,
                distance_features(&qm, eps, true)?.broadcast_mul(&w)?,
            ],
            D::Minus1,
        )?
        .reshape((b, h, nq, 12 * hc))?;
        let qs = qs.reshape((b, nq, hs, h))?.permute((0, 3, 1, 2))?;
        let q_feat = Tensor::cat(&[q_feat, qs.contiguous()?], D::Minus1)?;
        let k_feat = Tensor::cat(
            &[
                km.index_select(&idx, 3)?,
                distance_features(&km, eps, false)?,
            ],
            D::Minus1,
        )?
        .reshape((bk, 1, nk, 12 * hc))?;
        let k_feat = Tensor::cat(&[k_feat, ks.reshape((bk, 1, nk, hs))?], D::Minus1)?;
        let v_feat = Tensor::cat(
            &[
                vm.reshape((bk, 1, nk, 16 * hc))?,
                vs.reshape((bk, 1, nk, hs))?,
            ],
            D::Minus1,
        )?;
        let (dq, dv) = (12 * hc + hs, 16 * hc + hs);
        let scale = 1.0 / (dq as f64).sqrt();
        let o = if bk == 1 && b > 1 {
            // Keys shared by the whole batch: one group per head, the batch's queries as rows,
            // so the keys are copied H times instead of B H times.
            let q_rows = q_feat.permute((1, 0, 2, 3))?.reshape((h, b * nq, dq))?;
            let k_feat = k_feat.broadcast_as((h, 1, nk, dq))?.reshape((h, nk, dq))?;
            let v_feat = v_feat.broadcast_as((h, 1, nk, dv))?.reshape((h, nk, dv))?;
            attention(&q_rows, &k_feat, &v_feat, scale)?
                .reshape((h, b, nq, dv))?
                .permute((1, 0, 2, 3))?
        } else {
            let k_feat = k_feat
                .broadcast_as((b, h, nk, dq))?
                .reshape((b * h, nk, dq))?;
            let v_feat = v_feat
                .broadcast_as((b, h, nk, dv))?
                .reshape((b * h, nk, dv))?;
            attention(&q_feat.reshape((b * h, nq, dq))?, &k_feat, &v_feat, scale)?
                .reshape((b, h, nq, dv))?
        };
        // Head-major merge: [B, Nq, H, Hc, 16] -> [B, Nq, H Hc, 16].
        let om = o
            .narrow(3, 0, 16 * hc)?
            .reshape((b, h, nq, hc, 16))?
            .permute((0, 2, 1, 3, 4))?
            .reshape((b, nq, h * hc, 16))?;
        let os = o
            .narrow(3, 16 * hc, hs)?
            .permute((0, 2, 1, 3))?
            .reshape((b, nq, h * hs))?;
        let (mv, s) = self.out.forward(&om, Some(&os))?;
        let s = s.ok_or_else(|| candle_core::Error::Msg(format!("{layer}: no output scalars")))?;
        Ok((mv, s))
    }
}

/// Multi-head (multi-query) geometric self-attention on `[B, N, C, 16]` / `[B, N, S]`.
#[derive(Clone, Debug)]
pub struct SelfAttention(AttentionCore);

impl SelfAttention {
    /// Self-attention on the residual stream of `cfg` (output width = input width).
    pub fn new(vb: VarBuilder, cfg: GatrConfig) -> Result<Self> {
        cfg.check("SelfAttention")?;
        let w = (cfg.mv_channels, cfg.s_channels);
        Ok(Self(AttentionCore::new(vb, cfg, w, w, w)?))
    }

    /// `(mv [B, N, C, 16], s [B, N, S])` to the same shapes.
    pub fn forward(&self, mv: &Tensor, s: &Tensor) -> Result<(Tensor, Tensor)> {
        self.0.forward("SelfAttention", mv, s, mv, s)
    }
}

/// Geometric cross-attention: queries from one token set, keys and values from another.
#[derive(Clone, Debug)]
pub struct CrossAttention(AttentionCore);

impl CrossAttention {
    /// Queries of width `cfg` (and output of that width), keys/values with `kv_mv`, `kv_s` channels.
    pub fn new(vb: VarBuilder, cfg: GatrConfig, kv_mv: usize, kv_s: usize) -> Result<Self> {
        cfg.check("CrossAttention")?;
        let w = (cfg.mv_channels, cfg.s_channels);
        Ok(Self(AttentionCore::new(vb, cfg, w, (kv_mv, kv_s), w)?))
    }

    /// Queries `(mv [B, Nq, C, 16], s [B, Nq, S])` over `(kv_mv [Bk, Nk, Ck, 16], kv_s [Bk, Nk, Sk])`
    /// with `Bk = B` or `Bk = 1` (one object shared by a batch of grasps).
    pub fn forward(
        &self,
        mv: &Tensor,
        s: &Tensor,
        kv_mv: &Tensor,
        kv_s: &Tensor,
    ) -> Result<(Tensor, Tensor)> {
        self.0.forward("CrossAttention", mv, s, kv_mv, kv_s)
    }
}
