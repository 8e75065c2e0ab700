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

#[inline(always)]
fn term<T: Real, const L: usize, const FUSED: bool>(
    o: &mut [[T; L]; DIM],
    x: &[[T; L]; DIM],
    y: &[[T; L]; DIM],
    t: Term,
) {
    let (xs, ys) = (&x[t.left as usize], &y[t.right as usize]);
    let acc = &mut o[t.out as usize];
    for l in 0..L {
        let a = if t.sign > 0 { xs[l] } else { -xs[l] };
        acc[l] = fma::<T, FUSED>(a, ys[l], acc[l]);
    }
}

macro_rules! block_fn {
    ($name:ident, $table:ident, $n:literal) => {
        #[inline(always)]
        fn $name<T: Real, const L: usize, const FUSED: bool>(x: &[[T; L]; DIM], y: &[[T; L]; DIM]) -> [[T; L]; DIM] {
            let mut o = [[T::ZERO; L]; DIM];
            seq!(N in 0..$n {
                term::<T, L, FUSED>(&mut o, x, y, $table[N]);
            });
            o
        }
    };
}

block_fn!(block_geometric, GEOMETRIC_PRODUCT, 192);
block_fn!(block_outer, OUTER_PRODUCT, 81);
block_fn!(block_join, JOIN, 81);

#[inline(always)]
fn gather<T: Real, const L: usize>(src: &[T], count: usize) -> [[T; L]; DIM] {
    let mut soa = [[T::ZERO; L]; DIM];
    for l in 0..count {
        let mv = &src[l * DIM..(l + 1) * DIM];
        for c in 0..DIM {
            soa[c][l] = mv[c];
        }
    }
    soa
}

#[inline(always)]
fn scatter<T: Real, const L: usize>(soa: &[[T; L]; DIM], dst: &mut [T], count: usize) {
    for l in 0..count {
        let mv = &mut dst[l * DIM..(l + 1) * DIM];
        for c in 0..DIM {
            mv[c] = soa[c][l];
        }
    }
}

#[inline(always)]
fn run<T: Real, const L: usize, const FUSED: bool>(
    product: Product,
    x: &[T],
    y: &[T],
    out: &mut [T],
) {
    let block = match product {
        Product::Geometric => block_geometric::<T, L, FUSED>,
        Product::Outer => block_outer::<T, L, FUSED>,
        Product::JoinKernel => block_join::<T, L, FUSED>,
    };
    let n = x.len() / DIM;
    let mut start = 0;
    while start < n {
        let count = L.min(n - start);
        let range = start * DIM..(start + count) * DIM;
        let xs = gather::<T, L>(&x[range.clone()], count);
        let ys = gather::<T, L>(&y[range.clone()], count);
        scatter(&block(&xs, &ys), &mut out[range], count);
        start += count;
    }
}

/// Scalar types with a batched kernel, dispatched on the CPU's instruction set.
pub trait BatchReal: Real {
    /// Runs `product` over the batch without checking lengths (callers check).
    fn bilinear_unchecked(product: Product, x: &[Self], y: &[Self], out: &mut [Self]);
}

macro_rules! impl_batch {
    ($t:ty, $l512:literal, $l256:literal, $lbase:literal) => {
        impl BatchReal for $t {
            fn bilinear_unchecked(product: Product, x: &[$t], y: &[$t], out: &mut [$t]) {
                #[cfg(target_arch = "x86_64")]
                {
                    #[target_feature(enable = "avx512f,avx2,fma")]
                    unsafe fn wide(p: Product, x: &[$t], y: &[$t], out: &mut [$t]) {
                        run::<$t, $l512, true>(p, x, y, out)
                    }
                    #[target_feature(enable = "avx2,fma")]
                    unsafe fn medium(p: Product, x: &[$t], y: &[$t], out: &mut [$t]) {
                        run::<$t, $l256, true>(p, x, y, out)
                    }
                    if std::arch::is_x86_feature_detected!("avx512f") {
                        // SAFETY: the CPU supports AVX-512F, checked just above.
                        return unsafe { wide(product, x, y, out) };
                    }
                    if std::arch::is_x86_feature_detected!("avx2")
                        && std::arch::is_x86_feature_detected!("fma")
                    {
                        // SAFETY: the CPU supports AVX2 and FMA, checked just above.
                        return unsafe { medium(product, x, y, out) };
                    }
                }
                run::<$t, $lbase, false>(product, x, y, out)
            }
        }
    };
}

impl_batch!(f32, 16, 8, 4);
impl_batch!(f64, 8, 4, 2);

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
