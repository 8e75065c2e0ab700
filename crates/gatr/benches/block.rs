//! Forward + backward timings of the GATr blocks against a plain transformer block of the same
//! width (`16 C + S` features per token), in one run, plus the peak memory of self-attention
//! over 2048 tokens. Prints a table of medians. `cargo bench -p gatr --bench block`.

use candle_core::{DType, Device, Module, Result, Tensor, D};
use candle_nn::VarBuilder;
use gatr::ops::attention::attention;
use gatr::{CrossAttentionBlock, GatrBlock, GatrConfig, ParamStore, SelfAttention};
use std::alloc::{GlobalAlloc, Layout};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// mimalloc with a byte counter, for the peak-memory figure.
struct Counting;

static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;
static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards every call to mimalloc unchanged; the counters are only statistics.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let now = CURRENT.fetch_add(l.size(), Ordering::Relaxed) + l.size();
        PEAK.fetch_max(now, Ordering::Relaxed);
        unsafe { ALLOC.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        CURRENT.fetch_sub(l.size(), Ordering::Relaxed);
        unsafe { ALLOC.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let now = CURRENT.fetch_add(new, Ordering::Relaxed) + new;
        PEAK.fetch_max(now, Ordering::Relaxed);
        CURRENT.fetch_sub(l.size(), Ordering::Relaxed);
        unsafe { ALLOC.realloc(p, l, new) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const C: usize = 16;
const S: usize = 32;
const HEADS: usize = 8;
const WIDTH: usize = 16 * C + S;

fn randn(shape: &[usize]) -> Result<Tensor> {
    Tensor::randn(0f32, 1.0, shape, &Device::Cpu)
}

/// Median milliseconds of `f` over `iters` runs after two warm-ups.
fn median_ms(iters: usize, f: &mut dyn FnMut() -> Result<()>) -> Result<f64> {
    f()?;
    f()?;
    let mut t = Vec::with_capacity(iters);
    for _ in 0..iters {
        let s = Instant::now();
        f()?;
        t.push(s.elapsed().as_secs_f64() * 1e3);
    }
    t.sort_by(|a, b| a.total_cmp(b));
    Ok(t[iters / 2])
}

fn loss(mv: &Tensor, s: &Tensor) -> Result<Tensor> {
    mv.sqr()?.sum_all()? + s.sqr()?.sum_all()?
}

/// Multiply-adds x 2 of one `EquiLinear` per token, as implemented (32 lanes per channel pair).
fn linear_flops(in_mv: usize, out_mv: usize, in_s: usize, out_s: usize) -> f64 {
    2.0 * (32 * in_mv * out_mv + in_s * out_mv + in_mv * out_s + in_s * out_s) as f64
}

/// Forward FLOPs of one GATr block per query token, attending to `nk` keys (each key token's own
/// projections counted with `kv_per_q`).
fn gatr_block_flops(cfg: GatrConfig, nk: usize, kv_per_q: f64) -> f64 {
    let (h, hc, hs) = (cfg.heads, cfg.head_mv, cfg.head_s);
    let q = linear_flops(C, h * hc, S, h * hs);
    let kv = 2.0 * linear_flops(C, hc, S, hs) * kv_per_q;
    let out = linear_flops(h * hc, C, h * hs, S);
    let att = 2.0 * (h * nk * ((12 * hc + hs) + (16 * hc + hs))) as f64;
    let bilinear = 4.0 * linear_flops(C, C / 2, S, 0)
        + 2.0 * (192 + 81) as f64 * (C / 2) as f64
        + linear_flops(C, 2 * C, S, 2 * S);
    let mlp_out = linear_flops(2 * C, C, 2 * S, S);
    q + kv + out + att + bilinear + mlp_out
}

/// Forward FLOPs of the plain block per query token.
fn plain_block_flops(nk: usize, kv_per_q: f64) -> f64 {
    let d = WIDTH as f64;
    2.0 * (2.0 * d * d + 2.0 * d * d * kv_per_q + 4.0 * d * d) + 2.0 * 2.0 * nk as f64 * d
}

/// A pre-norm transformer block of width `d`: attention (3 projections + output, same fused
/// attention op) and a GELU MLP with hidden width `2 d` (the GATr MLP's expansion).
struct PlainBlock {
    q: candle_nn::Linear,
    kv: candle_nn::Linear,
    out: candle_nn::Linear,
    up: candle_nn::Linear,
    down: candle_nn::Linear,
}

fn layer_norm(x: &Tensor) -> Result<Tensor> {
    let c = x.broadcast_sub(&x.mean_keepdim(D::Minus1)?)?;
    c.broadcast_div(&(c.sqr()?.mean_keepdim(D::Minus1)? + 1e-5)?.sqrt()?)
}

impl PlainBlock {
    fn new(vb: VarBuilder) -> Result<Self> {
        let d = WIDTH;
        Ok(Self {
            q: candle_nn::linear(d, d, vb.pp("q"))?,
            kv: candle_nn::linear(d, 2 * d, vb.pp("kv"))?,
            out: candle_nn::linear(d, d, vb.pp("out"))?,
            up: candle_nn::linear(d, 2 * d, vb.pp("up"))?,
            down: candle_nn::linear(2 * d, d, vb.pp("down"))?,
        })
    }

    fn heads(x: &Tensor) -> Result<Tensor> {
        let (b, n, d) = x.dims3()?;
        x.reshape((b, n, HEADS, d / HEADS))?
            .transpose(1, 2)?
            .contiguous()?
            .reshape((b * HEADS, n, d / HEADS))
    }

    fn forward(&self, x: &Tensor, kv: &Tensor) -> Result<Tensor> {
        let (b, n, d) = x.dims3()?;
        let h = layer_norm(x)?;
        let kvn = layer_norm(kv)?;
        let q = Self::heads(&self.q.forward(&h)?)?;
        let kvp = self.kv.forward(&kvn)?;
        let kvp = kvp.broadcast_as((b, kv.dim(1)?, 2 * d))?;
        let k = Self::heads(&kvp.narrow(2, 0, d)?)?;
        let v = Self::heads(&kvp.narrow(2, d, d)?)?;
        let o = attention(&q, &k, &v, 1.0 / ((d / HEADS) as f64).sqrt())?;
        let o = o
            .reshape((b, HEADS, n, d / HEADS))?
            .transpose(1, 2)?
            .reshape((b, n, d))?;
        let x = (x + self.out.forward(&o)?)?;
        let h = self.up.forward(&layer_norm(&x)?)?.gelu_erf()?;
        x + self.down.forward(&h)?
    }
}

struct Row {
    name: &'static str,
    gatr_ms: f64,
    plain_ms: f64,
    gatr_gflop: f64,
    plain_gflop: f64,
}

fn main() -> Result<()> {
    let candle_threads = gatr::threads::single_candle_pool();
    let dev = Device::Cpu;
    let cfg = GatrConfig::new(C, S, HEADS);
    let store = ParamStore::new(0);
    let vb = store.var_builder(DType::F32, &dev);
    let plain_store = ParamStore::new(1);
    let pvb = plain_store.var_builder(DType::F32, &dev);
    let iters = 11;
    let mut rows = Vec::new();

    // Object encoder block: 1 object, 512 tokens.
    {
        let block = GatrBlock::new(vb.pp("self"), cfg)?;
        let plain = PlainBlock::new(pvb.pp("self"))?;
        let (mv, s) = (randn(&[1, 512, C, 16])?, randn(&[1, 512, S])?);
        let reference = gatr::reference::data_reference(&mv)?;
        let gatr_ms = median_ms(iters, &mut || {
            let (a, b) = block.forward(&mv, &s, &reference)?;
            loss(&a, &b)?.backward().map(|_| ())
        })?;
        let x = randn(&[1, 512, WIDTH])?;
        let plain_ms = median_ms(iters, &mut || {
            plain
                .forward(&x, &x)?
                .sqr()?
                .sum_all()?
                .backward()
                .map(|_| ())
        })?;
        rows.push(Row {
            name: "self-attention block [1 x 512 tokens]",
            gatr_ms,
            plain_ms,
            gatr_gflop: 3.0 * 512.0 * gatr_block_flops(cfg, 512, 1.0) / 1e9,
            plain_gflop: 3.0 * 512.0 * plain_block_flops(512, 1.0) / 1e9,
        });
    }
    // Grasp decoder block: 64 grasps x 8 tokens over 128 shared object tokens.
    {
        let block = CrossAttentionBlock::new(vb.pp("cross"), cfg, C, S)?;
        let plain = PlainBlock::new(pvb.pp("cross"))?;
        let (mv, s) = (randn(&[64, 8, C, 16])?, randn(&[64, 8, S])?);
        let (kv, kvs) = (randn(&[1, 128, C, 16])?, randn(&[1, 128, S])?);
        let reference = gatr::reference::data_reference(&mv)?;
        let gatr_ms = median_ms(iters, &mut || {
            let (a, b) = block.forward(&mv, &s, &kv, &kvs, &reference)?;
            loss(&a, &b)?.backward().map(|_| ())
        })?;
        let (x, kvx) = (randn(&[64, 8, WIDTH])?, randn(&[1, 128, WIDTH])?);
        let plain_ms = median_ms(iters, &mut || {
            plain
                .forward(&x, &kvx)?
                .sqr()?
                .sum_all()?
                .backward()
                .map(|_| ())
        })?;
        let per_q = 128.0 / 512.0;
        rows.push(Row {
            name: "cross-attention block [64 x 8 -> 128]",
            gatr_ms,
            plain_ms,
            gatr_gflop: 3.0 * 512.0 * gatr_block_flops(cfg, 128, per_q) / 1e9,
            plain_gflop: 3.0 * 512.0 * plain_block_flops(128, per_q) / 1e9,
        });
    }
    println!("fwd+bwd, f32, {} rayon threads, CANDLE_NUM_THREADS={candle_threads}, median of {iters}; GFLOP = 3 x forward FLOPs (matmul-like terms only)", rayon::current_num_threads());
    println!(
        "{:<40} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>7}",
        "workload", "GATr ms", "GFLOP", "GFLOP/s", "plain ms", "GFLOP", "GFLOP/s", "ratio"
    );
    for r in &rows {
        println!(
            "{:<40} {:>10.2} {:>10.3} {:>10.1} {:>10.2} {:>10.3} {:>10.1} {:>7.2}",
            r.name,
            r.gatr_ms,
            r.gatr_gflop,
            r.gatr_gflop / r.gatr_ms * 1e3,
            r.plain_ms,
            r.plain_gflop,
            r.plain_gflop / r.plain_ms * 1e3,
            r.gatr_ms / r.plain_ms
        );
    }

    // Self-attention layer over 2048 tokens: peak heap during forward + backward.
    {
        let att = SelfAttention::new(vb.pp("big"), cfg)?;
        let (mv, s) = (randn(&[1, 2048, C, 16])?, randn(&[1, 2048, S])?);
        let base = CURRENT.load(Ordering::Relaxed);
        PEAK.store(base, Ordering::Relaxed);
        let start = Instant::now();
        let (a, b) = att.forward(&mv, &s)?;
        let grads = loss(&a, &b)?.backward()?;
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let peak = PEAK.load(Ordering::Relaxed) - base;
        drop(grads);
        println!(
            "self-attention layer [1 x 2048 tokens] fwd+bwd: {ms:.1} ms, peak heap above baseline {:.1} MiB",
            peak as f64 / (1024.0 * 1024.0)
        );
    }
    Ok(())
}
