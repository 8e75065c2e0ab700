//! The geometric product and the join kernel as custom ops with hand-written backward passes
//! (GATr reference code: `gatr/primitives/bilinear.py`, `gatr/primitives/dual.py`, equivariant
//! join, `gatr/layers/mlp/geometric_bilinears.py`).
//!
//! A sparse bilinear map `out[o] = sum_t s_t x[l_t] y[r_t]` has the gradients
//! `dL/dx[l] = sum_t s_t g[o_t] y[r_t]` and `dL/dy[r] = sum_t s_t x[l_t] g[o_t]`: the same terms with
//! the roles of the indices permuted. The forward runs `pga::kernel`; the backward runs the
//! permuted tables through the same structure-of-arrays pattern (one FMA per term and lane).

use super::scalar::{check_float, slice, storage, with_slice};
use super::simd::{fma, simd_dispatch};
use super::Scalar;
use candle_core::backend::BackendStorage;
use candle_core::{CpuStorage, CustomOp2, Layout, Result, Shape, Tensor};
use pga::kernel::Product;
use pga::tables::{Term, GEOMETRIC_PRODUCT, JOIN};
use rayon::prelude::*;
use seq_macro::seq;

const DIM: usize = 16;
/// Multivectors per structure-of-arrays block.
const LANES: usize = 16;
/// Multivectors per parallel task.
const CHUNK: usize = 1024;

/// Terms of `dL/dx`: `gx[l] += s g[o] y[r]` written as `out = left (.) right` with left = g.
const fn grad_left<const N: usize>(table: [Term; N]) -> [Term; N] {
    let mut out = table;
    let mut i = 0;
    while i < N {
        let t = table[i];
        out[i] = Term {
            out: t.left,
            left: t.out,
            right: t.right,
            sign: t.sign,
        };
        i += 1;
    }
    out
}

/// Terms of `dL/dy`: `gy[r] += s x[l] g[o]` written as `out = left (.) right` with right = g.
const fn grad_right<const N: usize>(table: [Term; N]) -> [Term; N] {
    let mut out = table;
    let mut i = 0;
    while i < N {
        let t = table[i];
        out[i] = Term {
            out: t.right,
            left: t.left,
            right: t.out,
            sign: t.sign,
        };
        i += 1;
    }
    out
}

const GP_DX: [Term; 192] = grad_left(GEOMETRIC_PRODUCT);
const GP_DY: [Term; 192] = grad_right(GEOMETRIC_PRODUCT);
const JOIN_DX: [Term; 81] = grad_left(JOIN);
const JOIN_DY: [Term; 81] = grad_right(JOIN);

type Soa<T> = [[T; LANES]; DIM];

#[inline(always)]
fn term<T: Scalar, const FUSED: bool>(o: &mut Soa<T>, a: &Soa<T>, b: &Soa<T>, t: Term) {
    let (xs, ys) = (&a[t.left as usize], &b[t.right as usize]);
    let acc = &mut o[t.out as usize];
    for l in 0..LANES {
        let v = if t.sign > 0 { xs[l] } else { -xs[l] };
        acc[l] = fma::<T, FUSED>(v, ys[l], acc[l]);
    }
}

macro_rules! block_fn {
    ($name:ident, $table:ident, $n:literal) => {
        #[inline(always)]
        fn $name<T: Scalar, const FUSED: bool>(a: &Soa<T>, b: &Soa<T>) -> Soa<T> {
            let mut o = [[T::ZERO; LANES]; DIM];
            seq!(N in 0..$n {
                term::<T, FUSED>(&mut o, a, b, $table[N]);
            });
            o
        }
    };
}

block_fn!(block_gp_dx, GP_DX, 192);
block_fn!(block_gp_dy, GP_DY, 192);
block_fn!(block_join_dx, JOIN_DX, 81);
block_fn!(block_join_dy, JOIN_DY, 81);

#[inline(always)]
fn gather<T: Scalar>(src: &[T], count: usize) -> Soa<T> {
    let mut soa = [[T::ZERO; LANES]; DIM];
    for l in 0..count {
        for c in 0..DIM {
            soa[c][l] = src[l * DIM + c];
        }
    }
    soa
}

#[inline(always)]
fn scatter<T: Scalar>(soa: &Soa<T>, dst: &mut [T], count: usize) {
    for l in 0..count {
        for c in 0..DIM {
            dst[l * DIM + c] = soa[c][l];
        }
    }
}

/// Which permuted table a backward kernel runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum GradTable {
    GeometricLeft,
    GeometricRight,
    JoinLeft,
    JoinRight,
}

/// One block of `table`'s product, called directly (not through a function pointer) so that the
/// block kernels inline into the `simd_dispatch!` copies and `mul_add` compiles to FMAs.
#[inline(always)]
fn grad_block<T: Scalar, const FUSED: bool>(table: GradTable, a: &Soa<T>, b: &Soa<T>) -> Soa<T> {
    match table {
        GradTable::GeometricLeft => block_gp_dx::<T, FUSED>(a, b),
        GradTable::GeometricRight => block_gp_dy::<T, FUSED>(a, b),
        GradTable::JoinLeft => block_join_dx::<T, FUSED>(a, b),
        GradTable::JoinRight => block_join_dy::<T, FUSED>(a, b),
    }
}

#[inline(always)]
fn grad_body<T: Scalar, const FUSED: bool>(table: GradTable, a: &[T], b: &[T], out: &mut [T]) {
    let n = a.len() / DIM;
    let mut start = 0;
    while start < n {
        let count = LANES.min(n - start);
        let range = start * DIM..(start + count) * DIM;
        let (ga, gb) = (
            gather(&a[range.clone()], count),
            gather(&b[range.clone()], count),
        );
        scatter(
            &grad_block::<T, FUSED>(table, &ga, &gb),
            &mut out[range],
            count,
        );
        start += count;
    }
}

simd_dispatch!(
    /// One chunk of a backward product (lengths checked by the caller).
    fn grad_chunk(table: GradTable, a: &[T], b: &[T], out: &mut [T]) => grad_body
);

/// `out = op(a, b)` over `[n, 16]` batches, in parallel chunks.
fn run_parallel<T: Scalar>(a: &[T], b: &[T], f: impl Fn(&[T], &[T], &mut [T]) + Sync) -> Vec<T> {
    let mut out = vec![T::ZERO; a.len()];
    out.par_chunks_mut(CHUNK * DIM)
        .zip(a.par_chunks(CHUNK * DIM).zip(b.par_chunks(CHUNK * DIM)))
        .for_each(|(o, (x, y))| f(x, y, o));
    out
}

/// Checks that two operands of a bilinear op have the same `[..., 16]` shape and dtype.
fn check_operands(op: &str, x: &Tensor, y: &Tensor) -> Result<()> {
    check_float(op, x.dtype())?;
    if x.dtype() != y.dtype() {
        candle_core::bail!("{op}: dtypes differ, {:?} and {:?}", x.dtype(), y.dtype());
    }
    if x.dims() != y.dims() || x.dims().last() != Some(&DIM) {
        candle_core::bail!(
            "{op}: operands must share one shape [..., 16], got {:?} and {:?}",
            x.dims(),
            y.dims()
        );
    }
    Ok(())
}

/// A sparse bilinear product of two `[..., 16]` tensors (forward and backward).
#[derive(Clone, Copy, Debug)]
struct BilinearOp(Product);

impl BilinearOp {
    fn label(self) -> &'static str {
        match self.0 {
            Product::Geometric => "geometric product",
            Product::Outer => "outer product",
            Product::JoinKernel => "join",
        }
    }

    fn fwd<T: Scalar>(self, x: &[T], y: &[T]) -> Vec<T> {
        run_parallel(x, y, |x, y, o| T::bilinear_unchecked(self.0, x, y, o))
    }
}

impl CustomOp2 for BilinearOp {
    fn name(&self) -> &'static str {
        self.label()
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        let name = self.label();
        let out = match s1.dtype() {
            candle_core::DType::F32 => {
                storage(self.fwd::<f32>(slice(name, s1, l1)?, slice(name, s2, l2)?))
            }
            candle_core::DType::F64 => {
                storage(self.fwd::<f64>(slice(name, s1, l1)?, slice(name, s2, l2)?))
            }
            d => candle_core::bail!("{name}: dtype {d:?} is not supported (F32 or F64)"),
        };
        Ok((out, l1.shape().clone()))
    }

    fn bwd(
        &self,
        x: &Tensor,
        y: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>)> {
        let (left, right) = match self.0 {
            Product::Geometric => (GradTable::GeometricLeft, GradTable::GeometricRight),
            Product::JoinKernel => (GradTable::JoinLeft, GradTable::JoinRight),
            Product::Outer => candle_core::bail!("outer product: no backward pass"),
        };
        let gx = grad.apply_op2_no_bwd(y, &GradOp(left))?;
        let gy = x.apply_op2_no_bwd(grad, &GradOp(right))?;
        Ok((Some(gx), Some(gy)))
    }
}

/// One backward product `out = table(a, b)` (no backward of its own).
#[derive(Clone, Copy, Debug)]
struct GradOp(GradTable);

impl CustomOp2 for GradOp {
    fn name(&self) -> &'static str {
        "bilinear backward"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        let name = self.name();
        let table = self.0;
        let out = match s1.dtype() {
            candle_core::DType::F32 => storage(run_parallel::<f32>(
                slice(name, s1, l1)?,
                slice(name, s2, l2)?,
                |a, b, o| grad_chunk(table, a, b, o),
            )),
            candle_core::DType::F64 => storage(run_parallel::<f64>(
                slice(name, s1, l1)?,
                slice(name, s2, l2)?,
                |a, b, o| grad_chunk(table, a, b, o),
            )),
            d => candle_core::bail!("{name}: dtype {d:?} is not supported (F32 or F64)"),
        };
        Ok((out, l1.shape().clone()))
    }
}

fn apply(op: BilinearOp, x: &Tensor, y: &Tensor) -> Result<Tensor> {
    check_operands(op.label(), x, y)?;
    x.contiguous()?.apply_op2(&y.contiguous()?, op)
}

/// Channel-wise geometric product `x y` of two `[..., 16]` tensors (differentiable).
pub fn geometric_product(x: &Tensor, y: &Tensor) -> Result<Tensor> {
    apply(BilinearOp(Product::Geometric), x, y)
}

/// Channel-wise join kernel `J(J(x) ^ J(y))` of two `[..., 16]` tensors (differentiable); GATr's
/// equivariant join multiplies it by the reference's e123 component (GATr reference code:
/// `gatr/primitives/dual.py`, equivariant join).
pub fn join_kernel(x: &Tensor, y: &Tensor) -> Result<Tensor> {
    apply(BilinearOp(Product::JoinKernel), x, y)
}

/// Reads a `[..., 16]` tensor into multivectors (for tests and references).
pub fn to_multivectors<T: Scalar>(t: &Tensor) -> Result<Vec<pga::Multivector<T>>> {
    if t.dims().last() != Some(&DIM) {
        candle_core::bail!("to_multivectors: expected [..., 16], got {:?}", t.dims());
    }
    with_slice::<T, _>("to_multivectors", &t.to_dtype(T::DTYPE)?, |s| {
        Ok(s.chunks_exact(DIM)
            .map(|c| pga::Multivector(core::array::from_fn(|i| c[i])))
            .collect())
    })
}
