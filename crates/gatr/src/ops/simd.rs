//! Run-time selection of the widest instruction set for the hand-written kernels.
//!
//! A kernel is an `#[inline(always)]` function generic over the element type and a `FUSED` flag
//! (whether `mul_add` may be used, i.e. whether the CPU has FMA). [`simd_dispatch!`] wraps it in
//! copies compiled for AVX-512 and AVX2+FMA and picks one at run time, as `pga::kernel` does.

/// `a * b + c`, fused when the compiled-for CPU has FMA.
#[inline(always)]
pub(crate) fn fma<T: super::Scalar, const FUSED: bool>(a: T, b: T, c: T) -> T {
    if FUSED {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// Defines `pub(crate) fn $name<T: Scalar>(args)` that runs `$body::<T, FUSED>(args)` compiled
/// for the best available x86 instruction set (baseline elsewhere).
macro_rules! simd_dispatch {
    ($(#[$m:meta])* fn $name:ident($($arg:ident : $ty:ty),* $(,)?) => $body:ident) => {
        $(#[$m])*
        fn $name<T: $crate::ops::Scalar>($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx2,fma")]
                unsafe fn wide<T: $crate::ops::Scalar>($($arg: $ty),*) {
                    $body::<T, true>($($arg),*)
                }
                #[target_feature(enable = "avx2,fma")]
                unsafe fn medium<T: $crate::ops::Scalar>($($arg: $ty),*) {
                    $body::<T, true>($($arg),*)
                }
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU supports AVX-512F, checked just above.
                    return unsafe { wide::<T>($($arg),*) };
                }
                if std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
                {
                    // SAFETY: the CPU supports AVX2 and FMA, checked just above.
                    return unsafe { medium::<T>($($arg),*) };
                }
            }
            $body::<T, false>($($arg),*)
        }
    };
}

pub(crate) use simd_dispatch;
