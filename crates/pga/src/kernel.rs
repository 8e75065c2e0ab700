//! Batched sparse products over flat arrays of multivectors (`[n, 16]`, row-major).
//!
//! Each kernel evaluates `out[b, i] = sum_t sign_t x[b, left_t] y[b, right_t]` over the sparse
//! terms of [`crate::tables`] (192 for the geometric product, 81 for the outer product and the
//! join kernel). Multivectors are processed in blocks of `L` (transposed to structure-of-arrays on
//! the stack so that one SIMD register holds one component of `L` multivectors), and every term is
//! unrolled at compile time with its indices as constants: one fused multiply-add per term and
//! lane. The widest instruction set the CPU offers (AVX-512, AVX2+FMA, else baseline SSE2) is
//! chosen at run time, so the same binary runs everywhere.
//!
//! NaN and infinities propagate as in IEEE arithmetic.

use crate::blade::DIM;
use crate::error::PgaError;
use crate::real::Real;
use crate::tables::{Term, GEOMETRIC_PRODUCT, JOIN, OUTER_PRODUCT};
use seq_macro::seq;

/// The sparse bilinear products with batched kernels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Product {
    /// The geometric product (192 terms).
    Geometric,
    /// The outer product (81 terms).
    Outer,
    /// The join kernel `J(J(x) ^ J(y))`, without the reference factor (81 terms).
    JoinKernel,
}

impl Product {
    /// The sparse terms of the product.
    pub fn terms(self) -> &'static [Term] {
        match self {
            Product::Geometric => &GEOMETRIC_PRODUCT,
            Product::Outer => &OUTER_PRODUCT,
            Product::JoinKernel => &JOIN,
        }
    }
}

#[inline(always)]
fn fma<T: Real, const FUSED: bool>(a: T, b: T, c: T) -> T {
    if FUSED {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// A term list reordered by output component, so that each output's accumulator stays in one
/// register while its terms are summed (a stable counting sort, evaluated at compile time).
const fn by_output<const N: usize>(terms: [Term; N]) -> [Term; N] {
    let mut sorted = terms;
    let mut n = 0;
    let mut out = 0;
    while out < DIM {
        let mut i = 0;
        while i < N {
            if terms[i].out as usize == out {
                sorted[n] = terms[i];
                n += 1;
            }
            i += 1;
        }
        out += 1;
    }
    sorted
}

const GEOMETRIC_BY_OUTPUT: [Term; 192] = by_output(GEOMETRIC_PRODUCT);
const OUTER_BY_OUTPUT: [Term; 81] = by_output(OUTER_PRODUCT);
const JOIN_BY_OUTPUT: [Term; 81] = by_output(JOIN);

/// `L` multivectors in structure-of-arrays form: `block[component][lane]`.
type Block<T, const L: usize> = [[T; L]; DIM];

#[inline(always)]
fn term<T: Real, const L: usize, const FUSED: bool>(o: &mut Block<T, L>, x: &Block<T, L>, y: &Block<T, L>, t: Term) {
    let (xs, ys) = (&x[t.left as usize], &y[t.right as usize]);
    let acc = &mut o[t.out as usize];
    for l in 0..L {
        let a = if t.sign > 0 { xs[l] } else { -xs[l] };
        acc[l] = fma::<T, FUSED>(a, ys[l], acc[l]);
    }
}

/// Copies `count <= L` row-major multivectors into a block, zero-padding the other lanes.
#[inline(always)]
fn gather<T: Real, const L: usize>(src: &[T], count: usize, soa: &mut Block<T, L>) {
    for (c, component) in soa.iter_mut().enumerate() {
        for (l, v) in component.iter_mut().enumerate() {
            *v = if l < count { src[l * DIM + c] } else { T::ZERO };
        }
    }
}

/// Copies the first `count` lanes of a block back to row-major multivectors.
#[inline(always)]
fn scatter<T: Real, const L: usize>(soa: &Block<T, L>, dst: &mut [T], count: usize) {
    for l in 0..count {
        for c in 0..DIM {
            dst[l * DIM + c] = soa[c][l];
        }
    }
}

/// 16x16 in-register transposes for the AVX-512 `f32` path: one block of 16 multivectors is a
/// 16x16 matrix, and its transpose is the structure-of-arrays block (64 shuffles).
#[cfg(target_arch = "x86_64")]
mod transpose {
    use core::arch::x86_64::*;

    /// Transposes the 16x16 row-major matrix at `src` into `dst`.
    ///
    /// # Safety
    /// The CPU must support AVX-512F; `src` and `dst` must hold 256 values.
    #[target_feature(enable = "avx512f")]
    #[inline]
    pub unsafe fn transpose16(src: *const f32, dst: *mut f32) {
        let mut r: [__m512; 16] = core::array::from_fn(|i| _mm512_loadu_ps(src.add(16 * i)));
        let mut t = [_mm512_setzero_ps(); 16];
        for k in 0..8 {
            t[2 * k] = _mm512_unpacklo_ps(r[2 * k], r[2 * k + 1]);
            t[2 * k + 1] = _mm512_unpackhi_ps(r[2 * k], r[2 * k + 1]);
        }
        for k in 0..4 {
            let (a, b, c, d) = (t[4 * k], t[4 * k + 1], t[4 * k + 2], t[4 * k + 3]);
            let pd = |v: __m512| _mm512_castps_pd(v);
            r[4 * k] = _mm512_castpd_ps(_mm512_unpacklo_pd(pd(a), pd(c)));
            r[4 * k + 1] = _mm512_castpd_ps(_mm512_unpackhi_pd(pd(a), pd(c)));
            r[4 * k + 2] = _mm512_castpd_ps(_mm512_unpacklo_pd(pd(b), pd(d)));
            r[4 * k + 3] = _mm512_castpd_ps(_mm512_unpackhi_pd(pd(b), pd(d)));
        }
        for h in 0..2 {
            for k in 0..4 {
                t[8 * h + k] = _mm512_shuffle_f32x4::<0x88>(r[8 * h + k], r[8 * h + 4 + k]);
                t[8 * h + 4 + k] = _mm512_shuffle_f32x4::<0xdd>(r[8 * h + k], r[8 * h + 4 + k]);
            }
        }
        for k in 0..8 {
            r[k] = _mm512_shuffle_f32x4::<0x88>(t[k], t[8 + k]);
            r[8 + k] = _mm512_shuffle_f32x4::<0xdd>(t[k], t[8 + k]);
        }
        for (i, v) in r.iter().enumerate() {
            _mm512_storeu_ps(dst.add(16 * i), *v);
        }
    }
}

/// One kernel per (scalar type, lane count, instruction set, product): the 81 or 192 terms are
/// unrolled in the body, so every index is a constant of the generated code.
macro_rules! kernel {
    ($(#[$attr:meta])* $name:ident, $t:ty, $l:literal, $fused:literal, $table:ident, $n:literal, $load:ident, $store:ident) => {
        $(#[$attr])*
        unsafe fn $name(x: &[$t], y: &[$t], out: &mut [$t]) {
            let n = x.len() / DIM;
            let mut start = 0;
            let mut xs: Block<$t, $l> = [[0.0; $l]; DIM];
            let mut ys: Block<$t, $l> = [[0.0; $l]; DIM];
            while start < n {
                let count = $l.min(n - start);
                let range = start * DIM..(start + count) * DIM;
                $load(&x[range.clone()], count, &mut xs);
                $load(&y[range.clone()], count, &mut ys);
                let mut o: Block<$t, $l> = [[0.0; $l]; DIM];
                seq!(N in 0..$n {
                    term::<$t, $l, $fused>(&mut o, &xs, &ys, $table[N]);
                });
                $store(&o, &mut out[range], count);
                start += count;
            }
        }
    };
}

/// Loads a block of 16 `f32` multivectors with the AVX-512 transpose (scalar gather for tails).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn load16(src: &[f32], count: usize, soa: &mut Block<f32, 16>) {
    if count < 16 {
        return gather(src, count, soa);
    }
    transpose::transpose16(src.as_ptr(), soa.as_mut_ptr().cast());
}

/// Stores a block of 16 `f32` multivectors with the AVX-512 transpose (scalar scatter for tails).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn store16(soa: &Block<f32, 16>, dst: &mut [f32], count: usize) {
    if count < 16 {
        return scatter(soa, dst, count);
    }
    transpose::transpose16(soa.as_ptr().cast(), dst.as_mut_ptr());
}

macro_rules! kernels_for {
    ($module:ident, $t:ty, $l:literal, $fused:literal, $load:ident, $store:ident $(, $features:literal)?) => {
        mod $module {
            #[allow(unused_imports)]
            use super::*;
            kernel!($(#[target_feature(enable = $features)])? geometric, $t, $l, $fused, GEOMETRIC_BY_OUTPUT, 192, $load, $store);
            kernel!($(#[target_feature(enable = $features)])? outer, $t, $l, $fused, OUTER_BY_OUTPUT, 81, $load, $store);
            kernel!($(#[target_feature(enable = $features)])? join, $t, $l, $fused, JOIN_BY_OUTPUT, 81, $load, $store);

            /// Runs one product.
            ///
            /// # Safety
            /// The CPU must support the instruction set this module is compiled for.
            pub unsafe fn run(product: Product, x: &[$t], y: &[$t], out: &mut [$t]) {
                match product {
                    Product::Geometric => geometric(x, y, out),
                    Product::Outer => outer(x, y, out),
                    Product::JoinKernel => join(x, y, out),
                }
            }
        }
    };
}

#[cfg(target_arch = "x86_64")]
kernels_for!(f32_avx512, f32, 16, true, load16, store16, "avx512f,avx2,fma");
#[cfg(target_arch = "x86_64")]
kernels_for!(f32_avx2, f32, 8, true, gather, scatter, "avx2,fma");
kernels_for!(f32_base, f32, 4, false, gather, scatter);
#[cfg(target_arch = "x86_64")]
kernels_for!(f64_avx512, f64, 8, true, gather, scatter, "avx512f,avx2,fma");
#[cfg(target_arch = "x86_64")]
kernels_for!(f64_avx2, f64, 4, true, gather, scatter, "avx2,fma");
kernels_for!(f64_base, f64, 2, false, gather, scatter);

/// Scalar types with a batched kernel, dispatched on the CPU's instruction set.
pub trait BatchReal: Real {
    /// Runs `product` over the batch without checking lengths (callers check).
    fn bilinear_unchecked(product: Product, x: &[Self], y: &[Self], out: &mut [Self]);
}

macro_rules! impl_batch {
    ($t:ty, $wide:ident, $medium:ident, $base:ident) => {
        impl BatchReal for $t {
            fn bilinear_unchecked(product: Product, x: &[$t], y: &[$t], out: &mut [$t]) {
                #[cfg(target_arch = "x86_64")]
                {
                    if std::arch::is_x86_feature_detected!("avx512f") {
                        // SAFETY: the CPU supports AVX-512F, checked just above.
                        return unsafe { $wide::run(product, x, y, out) };
                    }
                    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
                        // SAFETY: the CPU supports AVX2 and FMA, checked just above.
                        return unsafe { $medium::run(product, x, y, out) };
                    }
                }
                // SAFETY: the baseline kernels use no optional instructions.
                unsafe { $base::run(product, x, y, out) }
            }
        }
    };
}

impl_batch!(f32, f32_avx512, f32_avx2, f32_base);
impl_batch!(f64, f64_avx512, f64_avx2, f64_base);

/// Checks a batch's lengths: `x`, `y` and `out` must all hold `n * 16` values.
fn check_lengths(what: &'static str, x: usize, y: usize, out: usize) -> Result<(), PgaError> {
    if x % DIM != 0 {
        return Err(PgaError::Length {
            what,
            expected: DIM * (x / DIM + 1),
            got: x,
        });
    }
    if x != y {
        return Err(PgaError::Mismatch {
            what,
            left: x,
            right: y,
        });
    }
    if x != out {
        return Err(PgaError::Mismatch {
            what,
            left: x,
            right: out,
        });
    }
    Ok(())
}

/// Batched product `out[b] = x[b] (op) y[b]` over `n` multivectors stored as `n * 16` values.
pub fn bilinear_batch<T: BatchReal>(
    product: Product,
    x: &[T],
    y: &[T],
    out: &mut [T],
) -> Result<(), PgaError> {
    let what = match product {
        Product::Geometric => "batched geometric product",
        Product::Outer => "batched outer product",
        Product::JoinKernel => "batched join",
    };
    check_lengths(what, x.len(), y.len(), out.len())?;
    T::bilinear_unchecked(product, x, y, out);
    Ok(())
}

/// Batched geometric product (see [`bilinear_batch`]).
pub fn geometric_product_batch<T: BatchReal>(
    x: &[T],
    y: &[T],
    out: &mut [T],
) -> Result<(), PgaError> {
    bilinear_batch(Product::Geometric, x, y, out)
}

/// Batched outer product (see [`bilinear_batch`]).
pub fn outer_product_batch<T: BatchReal>(x: &[T], y: &[T], out: &mut [T]) -> Result<(), PgaError> {
    bilinear_batch(Product::Outer, x, y, out)
}

/// Batched join kernel `J(J(x) ^ J(y))` (see [`bilinear_batch`]); multiply by the reference's
/// e123 component for GATr's equivariant join.
pub fn join_kernel_batch<T: BatchReal>(x: &[T], y: &[T], out: &mut [T]) -> Result<(), PgaError> {
    bilinear_batch(Product::JoinKernel, x, y, out)
}
