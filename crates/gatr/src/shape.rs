//! Shape checks shared by the layers: every mismatch is an error naming the layer and the shapes.

use candle_core::{Result, Tensor};

/// Checks `mv [..., channels, 16]` and returns its leading dims.
pub(crate) fn mv_lead<'a>(layer: &str, mv: &'a Tensor, channels: usize) -> Result<&'a [usize]> {
    let d = mv.dims();
    if d.len() < 2 || d[d.len() - 1] != 16 || d[d.len() - 2] != channels {
        candle_core::bail!("{layer}: multivectors must be [..., {channels}, 16], got {d:?}");
    }
    Ok(&d[..d.len() - 2])
}

/// Checks the scalars `s [..lead, channels]` (absent exactly when `channels == 0`).
pub(crate) fn check_scalars(
    layer: &str,
    s: Option<&Tensor>,
    lead: &[usize],
    channels: usize,
) -> Result<()> {
    match s {
        None if channels == 0 => Ok(()),
        None => candle_core::bail!("{layer}: expects {channels} scalar channels, got none"),
        Some(s) => {
            let d = s.dims();
            if channels == 0 {
                candle_core::bail!("{layer}: expects no scalar channels, got a tensor {d:?}");
            }
            if d.len() != lead.len() + 1 || &d[..lead.len()] != lead || d[lead.len()] != channels {
                candle_core::bail!("{layer}: scalars must be {lead:?} + [{channels}], got {d:?}");
            }
            Ok(())
        }
    }
}

/// Checks that two tensors share a dtype.
pub(crate) fn same_dtype(layer: &str, a: &Tensor, b: &Tensor) -> Result<()> {
    if a.dtype() != b.dtype() {
        candle_core::bail!(
            "{layer}: dtypes differ, {:?} and {:?}",
            a.dtype(),
            b.dtype()
        );
    }
    Ok(())
}
