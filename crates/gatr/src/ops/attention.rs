//! Fused scaled-dot-product attention with a memory-streaming backward (GATr reference code:
//! `gatr/primitives/attention.py`, its attention kernel).
//!
//! For every group `g` (batch x head), `O = softmax(s Q K^T) V` with `Q [n_q, d]`, `K [n_k, d]`,
//! `V [n_k, d_v]`. The forward keeps nothing but its output; the backward recomputes the
//! probabilities block by block (`B_Q` query rows at a time), so no `n_q x n_k` tensor outlives a
//! block (FlashAttention-2's recomputation, without tiling over keys):
//!
//! `P = softmax(s Q K^T)`, `D_i = sum_c dO_ic O_ic`, `dS = P . (dO V^T - D)`,
//! `dQ = s dS K`, `dK = s dS^T Q`, `dV = P^T dO`.
//!
//! Groups run in parallel; the block products use the `gemm` crate.

use super::scalar::{check_float, slice, storage, with_slice};
use super::Scalar;
use candle_core::backend::BackendStorage;
use candle_core::{CpuStorage, CustomOp3, DType, Layout, Result, Shape, Tensor};
use gemm::Parallelism;
use rayon::prelude::*;

/// Query rows per block.
const BLOCK_Q: usize = 64;

/// Shapes of one call.
#[derive(Clone, Copy, Debug)]
struct Dims {
    groups: usize,
    nq: usize,
    nk: usize,
    d: usize,
    dv: usize,
}

/// `dst (m x n) = alpha dst + beta lhs (m x k) rhs (k x n)` with explicit (row, column) strides.
#[allow(clippy::too_many_arguments)]
fn matmul<T: Scalar>(
    (m, n, k): (usize, usize, usize),
    dst: &mut [T],
    dst_rs: usize,
    accumulate: bool,
    lhs: &[T],
    (lhs_rs, lhs_cs): (usize, usize),
    rhs: &[T],
    (rhs_rs, rhs_cs): (usize, usize),
    beta: T,
) {
    debug_assert!(m == 0 || n == 0 || dst.len() >= (m - 1) * dst_rs + n);
    // SAFETY: the callers pass slices that cover every (row, column) addressed by the strides
    // (block sizes and strides are derived from the same `Dims`), and `dst` does not alias
    // `lhs` or `rhs`.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            dst_rs as isize,
            accumulate,
            lhs.as_ptr(),
            lhs_cs as isize,
            lhs_rs as isize,
            rhs.as_ptr(),
            rhs_cs as isize,
            rhs_rs as isize,
            T::ONE,
            beta,
            false,
            false,
            false,
            Parallelism::None,
        )
    }
}

/// Row-wise softmax of the scaled logits in place; terms with `z - max <`
/// [`Scalar::SOFTMAX_CUTOFF`] are 0 (the same in the forward and the recomputing backward).
fn softmax_rows<T: Scalar>(s: &mut [T], nk: usize, scale: T) {
    for row in s.chunks_exact_mut(nk) {
        let m = row.iter().fold(T::NEG_INFINITY, |m, &v| m.max_of(v)) * scale;
        let mut sum = T::ZERO;
        for v in row.iter_mut() {
            let z = *v * scale - m;
            *v = if z < T::SOFTMAX_CUTOFF {
                T::ZERO
            } else {
                z.exp()
            };
            sum += *v;
        }
        let inv = T::ONE / sum;
        row.iter_mut().for_each(|v| *v *= inv);
    }
}

/// `P` for query rows `rows` of one group: `[rows.len(), nk]`.
fn probabilities<T: Scalar>(
    d: Dims,
    q: &[T],
    k: &[T],
    rows: std::ops::Range<usize>,
    scale: T,
    p: &mut [T],
) {
    let bq = rows.len();
    matmul(
        (bq, d.nk, d.d),
        p,
        d.nk,
        false,
        &q[rows.start * d.d..],
        (d.d, 1),
        k,
        (1, d.d),
        T::ONE,
    );
    softmax_rows(&mut p[..bq * d.nk], d.nk, scale);
}

fn forward_group<T: Scalar>(d: Dims, q: &[T], k: &[T], v: &[T], scale: T, o: &mut [T]) {
    let mut p = vec![T::ZERO; BLOCK_Q * d.nk];
    for start in (0..d.nq).step_by(BLOCK_Q) {
        let rows = start..(start + BLOCK_Q).min(d.nq);
        let bq = rows.len();
        probabilities(d, q, k, rows, scale, &mut p);
        matmul(
            (bq, d.dv, d.nk),
            &mut o[start * d.dv..],
            d.dv,
            false,
            &p,
            (d.nk, 1),
            v,
            (d.dv, 1),
            T::ONE,
        );
    }
}

/// The forward inputs, output and output gradient of one group.
type GroupData<'a, T> = (&'a [T], &'a [T], &'a [T], &'a [T], &'a [T]);

/// Gradients of one group, written into `dq [nq, d]`, `dk [nk, d]`, `dv [nk, dv]`.
fn backward_group<T: Scalar>(
    d: Dims,
    (q, k, v, o, g): GroupData<T>,
    scale: T,
    dq: &mut [T],
    dk: &mut [T],
    dv: &mut [T],
) {
    let mut p = vec![T::ZERO; BLOCK_Q * d.nk];
    let mut ds = vec![T::ZERO; BLOCK_Q * d.nk];
    for start in (0..d.nq).step_by(BLOCK_Q) {
        let rows = start..(start + BLOCK_Q).min(d.nq);
        let bq = rows.len();
        probabilities(d, q, k, rows.clone(), scale, &mut p);
        let (gb, ob) = (&g[start * d.dv..], &o[start * d.dv..]);
        // dP = dO V^T
        matmul(
            (bq, d.nk, d.dv),
            &mut ds,
            d.nk,
            false,
            gb,
            (d.dv, 1),
            v,
            (1, d.dv),
            T::ONE,
        );
        for i in 0..bq {
            let di = (0..d.dv).fold(T::ZERO, |s, c| s + gb[i * d.dv + c] * ob[i * d.dv + c]);
            for j in 0..d.nk {
                let idx = i * d.nk + j;
                ds[idx] = p[idx] * (ds[idx] - di);
            }
        }
        matmul(
            (bq, d.d, d.nk),
            &mut dq[start * d.d..],
            d.d,
            false,
            &ds,
            (d.nk, 1),
            k,
            (d.d, 1),
            scale,
        );
        let qb = &q[start * d.d..];
        matmul(
            (d.nk, d.d, bq),
            dk,
            d.d,
            start > 0,
            &ds,
            (1, d.nk),
            qb,
            (d.d, 1),
            scale,
        );
        matmul(
            (d.nk, d.dv, bq),
            dv,
            d.dv,
            start > 0,
            &p,
            (1, d.nk),
            gb,
            (d.dv, 1),
            T::ONE,
        );
    }
}

fn dims_of(q: &[usize], k: &[usize], v: &[usize]) -> Result<Dims> {
    match (q, k, v) {
        (&[groups, nq, d], &[gk, nk, dk], &[gv, nkv, dv])
            if groups == gk && groups == gv && d == dk && nk == nkv && nk > 0 =>
        {
            Ok(Dims { groups, nq, nk, d, dv })
        }
        _ => candle_core::bail!(
            "attention: expected q [g, n_q, d], k [g, n_k, d], v [g, n_k, d_v] with n_k > 0, got {q:?}, {k:?}, {v:?}"
        ),
    }
}

/// `softmax(scale q k^T) v` per group.
#[derive(Clone, Copy, Debug)]
struct AttentionOp {
    scale: f64,
}

const NAME: &str = "attention";

impl AttentionOp {
    fn fwd<T: Scalar>(&self, d: Dims, q: &[T], k: &[T], v: &[T]) -> Vec<T> {
        let mut o = vec![T::ZERO; d.groups * d.nq * d.dv];
        if d.nq == 0 {
            return o;
        }
        let scale = <T as pga::Real>::from_f64(self.scale);
        o.par_chunks_mut(d.nq * d.dv)
            .enumerate()
            .for_each(|(g, og)| {
                let (qg, kg, vg) = (
                    &q[g * d.nq * d.d..(g + 1) * d.nq * d.d],
                    &k[g * d.nk * d.d..(g + 1) * d.nk * d.d],
                    &v[g * d.nk * d.dv..(g + 1) * d.nk * d.dv],
                );
                forward_group(d, qg, kg, vg, scale, og)
            });
        o
    }

    fn bwd_slices<T: Scalar>(
        &self,
        d: Dims,
        (q, k, v, o, g): GroupData<T>,
    ) -> (Vec<T>, Vec<T>, Vec<T>) {
        let scale = <T as pga::Real>::from_f64(self.scale);
        let mut dq = vec![T::ZERO; q.len()];
        let mut dk = vec![T::ZERO; k.len()];
        let mut dv = vec![T::ZERO; v.len()];
        if d.nq == 0 {
            return (dq, dk, dv);
        }
        dq.par_chunks_mut(d.nq * d.d)
            .zip(dk.par_chunks_mut(d.nk * d.d))
            .zip(dv.par_chunks_mut(d.nk * d.dv))
            .enumerate()
            .for_each(|(i, ((dqg, dkg), dvg))| {
                let qs = i * d.nq * d.d..(i + 1) * d.nq * d.d;
                let ks = i * d.nk * d.d..(i + 1) * d.nk * d.d;
                let vs = i * d.nk * d.dv..(i + 1) * d.nk * d.dv;
                let os = i * d.nq * d.dv..(i + 1) * d.nq * d.dv;
                let parts = (&q[qs], &k[ks], &v[vs], &o[os.clone()], &g[os]);
                backward_group(d, parts, scale, dqg, dkg, dvg)
            });
        (dq, dk, dv)
    }

    fn bwd_typed<T: Scalar>(
        &self,
        q: &Tensor,
        k: &Tensor,
        v: &Tensor,
        o: &Tensor,
        g: &Tensor,
    ) -> Result<(Tensor, Tensor, Tensor)> {
        let d = dims_of(q.dims(), k.dims(), v.dims())?;
        let (dq, dk, dv) = with_slice::<T, _>(NAME, q, |qs| {
            with_slice::<T, _>(NAME, k, |ks| {
                with_slice::<T, _>(NAME, v, |vs| {
                    with_slice::<T, _>(NAME, o, |os| {
                        with_slice::<T, _>(NAME, g, |gs| {
                            Ok(self.bwd_slices(d, (qs, ks, vs, os, gs)))
                        })
                    })
                })
            })
        })?;
        let dev = q.device();
        Ok((
            Tensor::from_vec(dq, q.shape(), dev)?,
            Tensor::from_vec(dk, k.shape(), dev)?,
            Tensor::from_vec(dv, v.shape(), dev)?,
        ))
    }
}

impl CustomOp3 for AttentionOp {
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
        let d = dims_of(l1.dims(), l2.dims(), l3.dims())?;
        let out = match s1.dtype() {
            DType::F32 => storage(self.fwd::<f32>(
                d,
                slice(NAME, s1, l1)?,
                slice(NAME, s2, l2)?,
                slice(NAME, s3, l3)?,
            )),
            DType::F64 => storage(self.fwd::<f64>(
                d,
                slice(NAME, s1, l1)?,
                slice(NAME, s2, l2)?,
                slice(NAME, s3, l3)?,
            )),
            dt => candle_core::bail!("{NAME}: dtype {dt:?} is not supported (F32 or F64)"),
        };
        Ok((out, Shape::from((d.groups, d.nq, d.dv))))
    }

    fn bwd(
        &self,
        q: &Tensor,
        k: &Tensor,
        v: &Tensor,
        res: &Tensor,
        grad: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let (dq, dk, dv) = match q.dtype() {
            DType::F32 => self.bwd_typed::<f32>(q, k, v, res, grad)?,
            DType::F64 => self.bwd_typed::<f64>(q, k, v, res, grad)?,
            dt => candle_core::bail!("{NAME}: dtype {dt:?} is not supported (F32 or F64)"),
        };
        Ok((Some(dq), Some(dk), Some(dv)))
    }
}

/// `softmax(scale q k^T) v` for `q [g, n_q, d]`, `k [g, n_k, d]`, `v [g, n_k, d_v]`
/// (differentiable in all three; memory `O(g (n_q + n_k)(d + d_v))` plus one block per thread).
pub fn attention(q: &Tensor, k: &Tensor, v: &Tensor, scale: f64) -> Result<Tensor> {
    check_float(NAME, q.dtype())?;
    if k.dtype() != q.dtype() || v.dtype() != q.dtype() {
        candle_core::bail!(
            "{NAME}: dtypes differ: q {:?}, k {:?}, v {:?}",
            q.dtype(),
            k.dtype(),
            v.dtype()
        );
    }
    dims_of(q.dims(), k.dims(), v.dims())?;
    q.contiguous()?
        .apply_op3(&k.contiguous()?, &v.contiguous()?, AttentionOp { scale })
}
