//! The element types the custom ops accept and the plumbing between candle storage and slices.

use candle_core::{CpuStorage, DType, Layout, Result, Tensor, WithDType};
use pga::BatchReal;

/// `f32` or `f64`: what the custom ops compute in.
pub trait Scalar: BatchReal + WithDType {
    /// Negative infinity (the identity of `max`).
    const NEG_INFINITY: Self;
    /// Softmax exponents `z - max` below this give probability 0: `e^z` is then far below the
    /// type's precision relative to the row's largest term (`e^-64 ~ 1.6e-28` for `f32`), and
    /// no subnormal numbers (100x slower on x86) reach the attention's matrix products.
    const SOFTMAX_CUTOFF: Self;
    /// `e^self`.
    fn exp(self) -> Self;
    /// The larger of the two (NaN-ignoring, as `f64::max`).
    fn max_of(self, other: Self) -> Self;
}

macro_rules! impl_scalar {
    ($t:ty, $cutoff:expr) => {
        impl Scalar for $t {
            const NEG_INFINITY: Self = <$t>::NEG_INFINITY;
            const SOFTMAX_CUTOFF: Self = $cutoff;
            #[inline(always)]
            fn exp(self) -> Self {
                <$t>::exp(self)
            }
            #[inline(always)]
            fn max_of(self, other: Self) -> Self {
                <$t>::max(self, other)
            }
        }
    };
}

impl_scalar!(f32, -64.0);
impl_scalar!(f64, -640.0);

/// The contiguous slice behind a CPU storage and layout, or an error naming `op`.
pub(crate) fn slice<'a, T: Scalar>(op: &str, s: &'a CpuStorage, l: &Layout) -> Result<&'a [T]> {
    let (start, end) = l.contiguous_offsets().ok_or_else(|| {
        candle_core::Error::Msg(format!(
            "{op}: input must be contiguous, got strides {:?}",
            l.stride()
        ))
    })?;
    Ok(&s.as_slice::<T>()?[start..end])
}

/// Runs `f` on the contiguous data of a CPU tensor (copying it first if it is strided).
pub(crate) fn with_slice<T: Scalar, R>(
    op: &str,
    t: &Tensor,
    f: impl FnOnce(&[T]) -> Result<R>,
) -> Result<R> {
    let t = t.contiguous()?;
    let (storage, layout) = t.storage_and_layout();
    match &*storage {
        candle_core::Storage::Cpu(cpu) => f(slice::<T>(op, cpu, layout)?),
        _ => candle_core::bail!("{op}: only CPU tensors are supported"),
    }
}

/// Dispatches on the dtype: `F32` and `F64` run, anything else is an error naming `op`.
pub(crate) fn check_float(op: &str, dtype: DType) -> Result<()> {
    match dtype {
        DType::F32 | DType::F64 => Ok(()),
        d => candle_core::bail!("{op}: dtype {d:?} is not supported (F32 or F64)"),
    }
}

/// Wraps a result vector as CPU storage.
pub(crate) fn storage<T: Scalar>(v: Vec<T>) -> CpuStorage {
    T::to_cpu_storage_owned(v)
}
