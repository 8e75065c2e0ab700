//! Hyper-parameters of the GATr layers (GATr reference code: `gatr/layers/attention/config.py`,
//! `gatr/layers/`).

/// Widths and attention settings shared by [`crate::GatrBlock`], [`crate::CrossAttentionBlock`]
/// and [`crate::Gatr`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GatrConfig {
    /// Multivector channels `C` of the residual stream.
    pub mv_channels: usize,
    /// Scalar channels `S` of the residual stream (> 0).
    pub s_channels: usize,
    /// Attention heads `H`.
    pub heads: usize,
    /// Multivector channels per head `Hc` (GATr: `max(2 C / H, 1)`).
    pub head_mv: usize,
    /// Scalar channels per head `Hs` (GATr: `max(2 S / H, 4)`).
    pub head_s: usize,
    /// The distance features' normaliser epsilon (GATr: 1e-3).
    pub attention_eps: f64,
}

impl GatrConfig {
    /// GATr's defaults for widths `C`, `S` and `heads` heads (multi-query attention).
    pub fn new(mv_channels: usize, s_channels: usize, heads: usize) -> Self {
        let heads = heads.max(1);
        Self {
            mv_channels,
            s_channels,
            heads,
            head_mv: (2 * mv_channels / heads).max(1),
            head_s: (2 * s_channels / heads).max(4),
            attention_eps: 1e-3,
        }
    }

    /// Checks the widths, naming `layer` in the error.
    pub(crate) fn check(&self, layer: &str) -> candle_core::Result<()> {
        if self.mv_channels == 0
            || self.s_channels == 0
            || self.heads == 0
            || self.head_mv == 0
            || self.head_s == 0
        {
            candle_core::bail!("{layer}: every width of the config must be positive, got {self:?}");
        }
        Ok(())
    }
}
