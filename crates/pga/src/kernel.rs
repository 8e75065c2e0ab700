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
fn term<T: Real, const L: usize, const FUSED: bool>(
    o: &mut Block<T, L>,
    x: &Block<T, L>,
    y: &Block<T, L>,
    t: Term,
) {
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
mod f32_avx512 {
    //! The AVX-512 `f32` path: a block of 16 row-major multivectors is a 16x16 matrix; it is
    //! transposed in registers (64 shuffles), multiplied with one FMA per term on 16 lanes, and
    //! transposed back. Tails shorter than 16 go through the AVX2 kernel.
    use super::*;
    use core::arch::x86_64::*;

    /// Transposes 16 registers holding a 16x16 matrix, in place.
    macro_rules! transpose16 {
        ($r:ident) => {{
            let mut t = [_mm512_setzero_ps(); 16];
            seq!(K in 0..8 {
                t[2 * K] = _mm512_unpacklo_ps($r[2 * K], $r[2 * K + 1]);
                t[2 * K + 1] = _mm512_unpackhi_ps($r[2 * K], $r[2 * K + 1]);
            });
            seq!(K in 0..4 {
                $r[4 * K] = _mm512_castpd_ps(_mm512_unpacklo_pd(_mm512_castps_pd(t[4 * K]), _mm512_castps_pd(t[4 * K + 2])));
                $r[4 * K + 1] = _mm512_castpd_ps(_mm512_unpackhi_pd(_mm512_castps_pd(t[4 * K]), _mm512_castps_pd(t[4 * K + 2])));
                $r[4 * K + 2] = _mm512_castpd_ps(_mm512_unpacklo_pd(_mm512_castps_pd(t[4 * K + 1]), _mm512_castps_pd(t[4 * K + 3])));
                $r[4 * K + 3] = _mm512_castpd_ps(_mm512_unpackhi_pd(_mm512_castps_pd(t[4 * K + 1]), _mm512_castps_pd(t[4 * K + 3])));
            });
            seq!(H in 0..2 {
                seq!(K in 0..4 {
                    t[8 * H + K] = _mm512_shuffle_f32x4::<0x88>($r[8 * H + K], $r[8 * H + 4 + K]);
                    t[8 * H + 4 + K] = _mm512_shuffle_f32x4::<0xdd>($r[8 * H + K], $r[8 * H + 4 + K]);
                });
            });
            seq!(K in 0..8 {
                $r[K] = _mm512_shuffle_f32x4::<0x88>(t[K], t[8 + K]);
                $r[8 + K] = _mm512_shuffle_f32x4::<0xdd>(t[K], t[8 + K]);
            });
        }};
    }

    macro_rules! kernel512 {
        ($name:ident, $table:ident, $n:literal, $product:expr) => {
            #[target_feature(enable = "avx512f,avx2,fma")]
            unsafe fn $name(x: &[f32], y: &[f32], out: &mut [f32]) {
                let blocks = x.len() / (16 * DIM);
                for b in 0..blocks {
                    let (px, py, po) = (x.as_ptr().add(b * 256), y.as_ptr().add(b * 256), out.as_mut_ptr().add(b * 256));
                    let mut xr = [_mm512_setzero_ps(); 16];
                    let mut yr = [_mm512_setzero_ps(); 16];
                    seq!(I in 0..16 {
                        xr[I] = _mm512_loadu_ps(px.add(16 * I));
                        yr[I] = _mm512_loadu_ps(py.add(16 * I));
                    });
                    transpose16!(xr);
                    transpose16!(yr);
                    let mut o = [_mm512_setzero_ps(); 16];
                    seq!(N in 0..$n {
                        let t = $table[N];
                        let (l, r, k) = (t.left as usize, t.right as usize, t.out as usize);
                        o[k] = if t.sign > 0 { _mm512_fmadd_ps(xr[l], yr[r], o[k]) } else { _mm512_fnmadd_ps(xr[l], yr[r], o[k]) };
                    });
                    transpose16!(o);
                    seq!(I in 0..16 {
                        _mm512_storeu_ps(po.add(16 * I), o[I]);
                    });
                }
                let done = blocks * 16 * DIM;
                super::f32_avx2::run($product, &x[done..], &y[done..], &mut out[done..]);
            }
        };
    }

    kernel512!(geometric, GEOMETRIC_BY_OUTPUT, 192, Product::Geometric);
    kernel512!(outer, OUTER_BY_OUTPUT, 81, Product::Outer);
    kernel512!(join, JOIN_BY_OUTPUT, 81, Product::JoinKernel);

    /// Runs one product.
    ///
    /// # Safety
    /// The CPU must support AVX-512F, AVX2 and FMA.
    pub unsafe fn run(product: Product, x: &[f32], y: &[f32], out: &mut [f32]) {
        match product {
            Product::Geometric => geometric(x, y, out),
            Product::Outer => outer(x, y, out),
            Product::JoinKernel => join(x, y, out),
        }
    }
}
#[cfg(target_arch = "x86_64")]
kernels_for!(f32_avx2, f32, 8, true, gather, scatter, "avx2,fma");
kernels_for!(f32_base, f32, 4, false, gather, scatter);
#[cfg(target_arch = "x86_64")]
kernels_for!(
    f64_avx512,
    f64,
    8,
    true,
    gather,
    scatter,
    "avx512f,avx2,fma"
);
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
                    if std::arch::is_x86_feature_detected!("avx2")
                        && std::arch::is_x86_feature_detected!("fma")
                    {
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
    if !x.is_multiple_of(DIM) {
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
