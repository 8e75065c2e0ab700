//! The equivariant linear map on multivector channels as one sparse custom op (GATr reference code:
//! `gatr/layers/linear.py`).
//!
//! `out[y, i] = sum_x sum_a w[y, x, a] B_a[i, j] x[x, j]` with the 9 normalised basis maps `B_a`.
//! Every `B_a` has at most one non-zero per output component: the grade projections are diagonal
//! (`i <- i`) and the four `e0`-maps send one source component to one target (`i <- src(i)`, e.g.
//! `e01 <- e1`). So with the 32 lanes `x2 = [x, P x]`, `(P x)[i] = x[src(i)]` (0 where `i` has no
//! source), the layer is
//!
//! `out[y, :] = sum_x (D[y, x] . x[x] + E[y, x] . P x[x])`,  `[D, E][y, x, :] = w[y, x, :] M`,
//!
//! with `M` the fixed `[9, 32]` expansion. Per token and channel pair that is 32 multiply-adds
//! (two 16-lane FMAs) instead of the 256 of a dense `16 x 16` block; GATr's einsum does the
//! dense form. `M` is applied by an ordinary (differentiable) matmul on the small weight tensor;
//! this op takes the expanded `[D, E]` weights and an additive term for the scalar component
//! (the scalar-channel contribution and bias, GATr reference code: `gatr/layers/linear.py`).

use super::scalar::{check_float, slice, storage};
use super::simd::{fma, simd_dispatch};
use super::Scalar;
use candle_core::backend::BackendStorage;
use candle_core::{CpuStorage, CustomOp2, CustomOp3, DType, Device, Layout, Result, Shape, Tensor};
use rayon::prelude::*;
use std::sync::OnceLock;

const DIM: usize = 16;
/// Lanes of the expanded weights: 16 for the diagonal part, 16 for the `e0` part.
pub const LANES: usize = 2 * DIM;
const NO_SOURCE: usize = usize::MAX;
/// Tokens per parallel task.
const CHUNK: usize = 64;

/// The basis maps in the lane layout of this op.
struct Layout32 {
    /// `[map][lane]`: the coefficient map `a` contributes to lane `l`.
    expansion: [[f64; LANES]; 9],
    /// `source[i]`: the component the `e0` part reads for output `i`, `NO_SOURCE` if none.
    source: [usize; DIM],
}

fn layout32() -> &'static Layout32 {
    static CELL: OnceLock<Layout32> = OnceLock::new();
    CELL.get_or_init(|| {
        let basis = pga::equivariant::linear_basis::<f64>();
        let mut expansion = [[0.0; LANES]; 9];
        let mut source = [NO_SOURCE; DIM];
        for (a, map) in basis.iter().enumerate() {
            for (i, row) in map.iter().enumerate() {
                for (j, &v) in row.iter().enumerate().filter(|(_, v)| **v != 0.0) {
                    if i == j {
                        expansion[a][i] = v;
                    } else {
                        assert!(
                            source[i] == NO_SOURCE || source[i] == j,
                            "two off-diagonal sources for one component"
                        );
                        source[i] = j;
                        expansion[a][DIM + i] = v;
                    }
                }
            }
        }
        Layout32 { expansion, source }
    })
}

/// The fixed `[9, 32]` matrix `M` that expands GATr's `[.., 9]` weights into the op's lanes.
pub fn expansion(dtype: DType, device: &Device) -> Result<Tensor> {
    let m = layout32()
        .expansion
        .iter()
        .flatten()
        .copied()
        .collect::<Vec<f64>>();
    Tensor::from_vec(m, (9, LANES), device)?.to_dtype(dtype)
}

/// Shapes of one call: tokens, input channels, output channels.
#[derive(Clone, Copy, Debug)]
struct Dims {
    tokens: usize,
    cin: usize,
    cout: usize,
}

/// `x2 = [x, P x]` for one token's channels.
#[inline(always)]
fn widen<T: Scalar>(x: &[T], x2: &mut [T]) {
    let src = &layout32().source;
    for (xc, wc) in x.chunks_exact(DIM).zip(x2.chunks_exact_mut(LANES)) {
        wc[..DIM].copy_from_slice(xc);
        for i in 0..DIM {
            wc[DIM + i] = if src[i] == NO_SOURCE {
                T::ZERO
            } else {
                xc[src[i]]
            };
        }
    }
}

#[inline(always)]
fn fwd_body<T: Scalar, const FUSED: bool>(d: Dims, x: &[T], de: &[T], add0: &[T], out: &mut [T]) {
    let mut x2 = vec![T::ZERO; d.cin * LANES];
    let tokens = x.len() / (d.cin * DIM);
    for t in 0..tokens {
        widen(&x[t * d.cin * DIM..(t + 1) * d.cin * DIM], &mut x2);
        for o in 0..d.cout {
            let mut acc = [T::ZERO; LANES];
            let w = &de[o * d.cin * LANES..(o + 1) * d.cin * LANES];
            for (wc, xc) in w.chunks_exact(LANES).zip(x2.chunks_exact(LANES)) {
                for l in 0..LANES {
                    acc[l] = fma::<T, FUSED>(wc[l], xc[l], acc[l]);
                }
            }
            let dst = &mut out[(t * d.cout + o) * DIM..(t * d.cout + o + 1) * DIM];
            for i in 0..DIM {
                dst[i] = acc[i] + acc[DIM + i];
            }
            dst[0] += add0[t * d.cout + o];
        }
    }
}

simd_dispatch!(
    /// Forward over a chunk of tokens.
    fn fwd_chunk(d: Dims, x: &[T], de: &[T], add0: &[T], out: &mut [T]) => fwd_body
);

/// Tokens handled together by the input-gradient kernel (each weight load feeds this many FMAs).
const GX_TOKENS: usize = 4;
/// Input channels handled together by the weight-gradient kernel (each gradient load feeds this
/// many FMAs).
const GW_CHANNELS: usize = 4;
/// Tokens per cache tile of the weight-gradient kernel: the widened inputs of one tile stay in
/// L2 while every output channel of a task passes over them.
const GW_TILE: usize = 64;

/// `gx2[t, x] = sum_y [D, E]^T[x, y] . [g[t, y], g[t, y]]` for `NT` tokens, each accumulator
/// held in registers over the output channels, then folded back through `P^T` into `gx`.
#[inline(always)]
fn grad_x_tokens<T: Scalar, const FUSED: bool, const NT: usize>(
    d: Dims,
    g: &[T],
    det: &[T],
    gx: &mut [T],
) {
    let src = &layout32().source;
    for x in 0..d.cin {
        let mut acc = [[T::ZERO; LANES]; NT];
        let w = &det[x * d.cout * LANES..(x + 1) * d.cout * LANES];
        for (o, wo) in w.chunks_exact(LANES).enumerate() {
            for (n, a) in acc.iter_mut().enumerate() {
                let go = &g[(n * d.cout + o) * DIM..(n * d.cout + o + 1) * DIM];
                for l in 0..DIM {
                    a[l] = fma::<T, FUSED>(wo[l], go[l], a[l]);
                    a[DIM + l] = fma::<T, FUSED>(wo[DIM + l], go[l], a[DIM + l]);
                }
            }
        }
        for (n, a) in acc.iter().enumerate() {
            let dc = &mut gx[(n * d.cin + x) * DIM..(n * d.cin + x + 1) * DIM];
            dc.copy_from_slice(&a[..DIM]);
            for i in 0..DIM {
                if src[i] != NO_SOURCE {
                    dc[src[i]] += a[DIM + i];
                }
            }
        }
    }
}

/// `dL/dx` for a chunk of tokens from the channel-transposed weights `det [in, out, 32]`.
#[inline(always)]
fn grad_x_body<T: Scalar, const FUSED: bool>(d: Dims, g: &[T], det: &[T], gx: &mut [T]) {
    let tokens = g.len() / (d.cout * DIM);
    let (gs, xs) = (d.cout * DIM, d.cin * DIM);
    let mut t = 0;
    while t + GX_TOKENS <= tokens {
        let (gb, xb) = (&g[t * gs..], &mut gx[t * xs..]);
        grad_x_tokens::<T, FUSED, GX_TOKENS>(d, gb, det, xb);
        t += GX_TOKENS;
    }
    for t in t..tokens {
        grad_x_tokens::<T, FUSED, 1>(d, &g[t * gs..], det, &mut gx[t * xs..]);
    }
}

simd_dispatch!(
    /// Input gradient over a chunk of tokens.
    fn grad_x_chunk(d: Dims, g: &[T], det: &[T], gx: &mut [T]) => grad_x_body
);

/// `gw[y, x..x + NX] += sum_{t in tokens} [g[t, y], g[t, y]] . x2[t, x..x + NX]`, the `NX`
/// accumulators held in registers over the tokens.
#[inline(always)]
fn grad_w_channels<T: Scalar, const FUSED: bool, const NX: usize>(
    d: Dims,
    (o, x): (usize, usize),
    tokens: std::ops::Range<usize>,
    g: &[T],
    x2: &[T],
    gw: &mut [T],
) {
    let mut acc = [[T::ZERO; LANES]; NX];
    for (n, a) in acc.iter_mut().enumerate() {
        a.copy_from_slice(&gw[(x + n) * LANES..(x + n + 1) * LANES]);
    }
    for t in tokens {
        let go = &g[(t * d.cout + o) * DIM..(t * d.cout + o + 1) * DIM];
        let xt = &x2[(t * d.cin + x) * LANES..(t * d.cin + x + NX) * LANES];
        for (a, xc) in acc.iter_mut().zip(xt.chunks_exact(LANES)) {
            for l in 0..DIM {
                a[l] = fma::<T, FUSED>(go[l], xc[l], a[l]);
                a[DIM + l] = fma::<T, FUSED>(go[l], xc[DIM + l], a[DIM + l]);
            }
        }
    }
    for (n, a) in acc.iter().enumerate() {
        gw[(x + n) * LANES..(x + n + 1) * LANES].copy_from_slice(a);
    }
}

/// `dL/d[D, E][y, :, :] = sum_t [g[t, y], g[t, y]] . x2[t]` for the output channels
/// `first..first + rows.len() / (in 32)`, token tile by token tile.
#[inline(always)]
fn grad_w_body<T: Scalar, const FUSED: bool>(
    d: Dims,
    first: usize,
    g: &[T],
    x2: &[T],
    rows: &mut [T],
) {
    let row = d.cin * LANES;
    for start in (0..d.tokens).step_by(GW_TILE) {
        let tile = start..(start + GW_TILE).min(d.tokens);
        for (r, gw) in rows.chunks_exact_mut(row).enumerate() {
            let o = first + r;
            let mut x = 0;
            while x + GW_CHANNELS <= d.cin {
                grad_w_channels::<T, FUSED, GW_CHANNELS>(d, (o, x), tile.clone(), g, x2, gw);
                x += GW_CHANNELS;
            }
            for x in x..d.cin {
                grad_w_channels::<T, FUSED, 1>(d, (o, x), tile.clone(), g, x2, gw);
            }
        }
    }
}

simd_dispatch!(
    /// Weight gradient of a run of output channels.
    fn grad_w_rows(d: Dims, first: usize, g: &[T], x2: &[T], rows: &mut [T]) => grad_w_body
);

fn forward<T: Scalar>(d: Dims, x: &[T], de: &[T], add0: &[T]) -> Vec<T> {
    let mut out = vec![T::ZERO; d.tokens * d.cout * DIM];
    out.par_chunks_mut(CHUNK * d.cout * DIM)
        .zip(x.par_chunks(CHUNK * d.cin * DIM))
        .zip(add0.par_chunks(CHUNK * d.cout))
        .for_each(|((o, x), a)| fwd_chunk(d, x, de, a, o));
    out
}

fn grad_x<T: Scalar>(d: Dims, g: &[T], de: &[T]) -> Vec<T> {
    let mut det = vec![T::ZERO; de.len()];
    for (o, wo) in de.chunks_exact(d.cin * LANES).enumerate() {
        for (x, w) in wo.chunks_exact(LANES).enumerate() {
            det[(x * d.cout + o) * LANES..(x * d.cout + o + 1) * LANES].copy_from_slice(w);
        }
    }
    let mut gx = vec![T::ZERO; d.tokens * d.cin * DIM];
    gx.par_chunks_mut(CHUNK * d.cin * DIM)
        .zip(g.par_chunks(CHUNK * d.cout * DIM))
        .for_each(|(gx, g)| grad_x_chunk(d, g, &det, gx));
    gx
}

fn grad_w<T: Scalar>(d: Dims, g: &[T], x: &[T]) -> Vec<T> {
    let mut x2 = vec![T::ZERO; d.tokens * d.cin * LANES];
    x2.par_chunks_mut(d.cin * LANES)
        .zip(x.par_chunks(d.cin * DIM))
        .for_each(|(w, x)| widen(x, w));
    let row = d.cin * LANES;
    let per_task = d.cout.div_ceil(2 * rayon::current_num_threads()).max(1);
    let mut gw = vec![T::ZERO; d.cout * row];
    gw.par_chunks_mut(per_task * row)
        .enumerate()
        .for_each(|(i, rows)| grad_w_rows(d, i * per_task, g, &x2, rows));
    gw
}

fn dims_of(op: &str, x: &Layout, de: &Layout) -> Result<Dims> {
    match (x.dims(), de.dims()) {
        (&[tokens, cin, DIM], &[cout, cin2, LANES]) if cin == cin2 => {
            Ok(Dims { tokens, cin, cout })
        }
        (a, b) => candle_core::bail!(
            "{op}: expected x [tokens, in, 16] and weights [out, in, 32], got {a:?} and {b:?}"
        ),
    }
}

/// `out = sum D . x + E . P x`, plus `add0` on the scalar component.
#[derive(Clone, Copy, Debug)]
struct LinearOp;

const NAME: &str = "EquiLinear op";

impl CustomOp3 for LinearOp {
    fn name(&self) -> &'static str {
        NAME
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
        s3: &CpuStorage,
        l3: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        let d = dims_of(NAME, l1, l2)?;
        if l3.dims() != [d.tokens, d.cout] {
            candle_core::bail!(
                "{NAME}: additive term must be [{}, {}], got {:?}",
                d.tokens,
                d.cout,
                l3.dims()
            );
        }
        let out = match s1.dtype() {
            DType::F32 => storage(forward::<f32>(
                d,
                slice(NAME, s1, l1)?,
                slice(NAME, s2, l2)?,
                slice(NAME, s3, l3)?,
            )),
            DType::F64 => storage(forward::<f64>(
                d,
                slice(NAME, s1, l1)?,
                slice(NAME, s2, l2)?,
                slice(NAME, s3, l3)?,
            )),
            dt => candle_core::bail!("{NAME}: dtype {dt:?} is not supported (F32 or F64)"),
        };
        Ok((out, Shape::from((d.tokens, d.cout, DIM))))
    }

    fn bwd(
        &self,
        x: &Tensor,
        de: &Tensor,
        _add0: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let grad = grad.contiguous()?;
        let gx = grad.apply_op2_no_bwd(de, &GradXOp)?;
        let gw = grad.apply_op2_no_bwd(x, &GradWOp { cout: de.dim(0)? })?;
        let g0 = grad.narrow(2, 0, 1)?.squeeze(2)?;
        Ok((Some(gx), Some(gw), Some(g0)))
    }
}

/// `dL/dx` from `(grad [tokens, out, 16], weights [out, in, 32])`.
#[derive(Clone, Copy, Debug)]
struct GradXOp;

impl CustomOp2 for GradXOp {
    fn name(&self) -> &'static str {
        "EquiLinear backward (input)"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        let name = self.name();
        let (tokens, cout) = (l1.dims()[0], l1.dims()[1]);
        let cin = l2.dims()[1];
        let d = Dims { tokens, cin, cout };
        let out = match s1.dtype() {
            DType::F32 => storage(grad_x::<f32>(d, slice(name, s1, l1)?, slice(name, s2, l2)?)),
            DType::F64 => storage(grad_x::<f64>(d, slice(name, s1, l1)?, slice(name, s2, l2)?)),
            dt => candle_core::bail!("{name}: dtype {dt:?} is not supported"),
        };
        Ok((out, Shape::from((tokens, cin, DIM))))
    }
}

/// `dL/d[D, E]` from `(grad [tokens, out, 16], x [tokens, in, 16])`.
#[derive(Clone, Copy, Debug)]
struct GradWOp {
    cout: usize,
}

impl CustomOp2 for GradWOp {
    fn name(&self) -> &'static str {
        "EquiLinear backward (weights)"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        let name = self.name();
        let (tokens, cin) = (l2.dims()[0], l2.dims()[1]);
        let d = Dims {
            tokens,
            cin,
            cout: self.cout,
        };
        let out = match s1.dtype() {
            DType::F32 => storage(grad_w::<f32>(d, slice(name, s1, l1)?, slice(name, s2, l2)?)),
            DType::F64 => storage(grad_w::<f64>(d, slice(name, s1, l1)?, slice(name, s2, l2)?)),
            dt => candle_core::bail!("{name}: dtype {dt:?} is not supported"),
        };
        Ok((out, Shape::from((self.cout, cin, LANES))))
    }
}

/// `out[t, y, :] = sum_x D[y, x] . x[t, x] + E[y, x] . P x[t, x]`, `out[t, y, 0] += add0[t, y]`
/// for `x [tokens, in, 16]`, expanded weights `de [out, in, 32]` and `add0 [tokens, out]`
/// (differentiable in all three).
pub fn equi_linear_expanded(x: &Tensor, de: &Tensor, add0: &Tensor) -> Result<Tensor> {
    check_float(NAME, x.dtype())?;
    if de.dtype() != x.dtype() || add0.dtype() != x.dtype() {
        candle_core::bail!(
            "{NAME}: dtypes differ: x {:?}, weights {:?}, additive term {:?}",
            x.dtype(),
            de.dtype(),
            add0.dtype()
        );
    }
    x.contiguous()?
        .apply_op3(&de.contiguous()?, &add0.contiguous()?, LinearOp)
}
