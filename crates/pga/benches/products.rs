//! Batched geometric product of 1e6 multivector pairs (f32, one core): the sparse unrolled kernel
//! against a dense 16x16x16 contraction (GATr's einsum form), and the machine's fused
//! multiply-add peak for the same work (192e6 FMAs), so that `t_peak / t_sparse` is the share of
//! the FMA-bound rate the kernel reaches. Run with `cargo bench -p pga`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use pga::kernel::geometric_product_batch;
use pga::tables::{dense, GEOMETRIC_PRODUCT};
use std::hint::black_box;

const PAIRS: usize = 1_000_000;

fn inputs() -> (Vec<f32>, Vec<f32>) {
    let x = (0..PAIRS * 16)
        .map(|i| ((i * 7919) % 1000) as f32 * 1e-3 - 0.5)
        .collect();
    let y = (0..PAIRS * 16)
        .map(|i| ((i * 104_729) % 1000) as f32 * 1e-3 - 0.5)
        .collect();
    (x, y)
}

/// `out_i = sum_j x_j sum_k G[i][j][k] y_k`: 4096 + 256 multiply-adds per pair.
#[inline(always)]
fn dense_product(table: &[[[f32; 16]; 16]], x: &[f32], y: &[f32], out: &mut [f32]) {
    for ((xv, yv), ov) in x
        .chunks_exact(16)
        .zip(y.chunks_exact(16))
        .zip(out.chunks_exact_mut(16))
    {
        for i in 0..16 {
            let mut acc = 0.0f32;
            for j in 0..16 {
                let mut s = 0.0f32;
                for k in 0..16 {
                    s = table[i][j][k].mul_add(yv[k], s);
                }
                acc = xv[j].mul_add(s, acc);
            }
            ov[i] = acc;
        }
    }
}

#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn dense_product_wide(table: &[[[f32; 16]; 16]], x: &[f32], y: &[f32], out: &mut [f32]) {
    dense_product(table, x, y, out)
}

/// The FMA peak of one core: 12 independent chains of 16-lane fused multiply-adds held in
/// registers, `iters * 192` FMAs per call (as many as `iters` sparse geometric products need).
#[target_feature(enable = "avx512f")]
unsafe fn fma_peak(iters: usize, a: f32, b: f32) -> f32 {
    use std::arch::x86_64::*;
    let (va, vb) = (_mm512_set1_ps(a), _mm512_set1_ps(b));
    let mut acc = [_mm512_set1_ps(1.0); 12];
    for _ in 0..iters {
        for v in acc.iter_mut() {
            *v = _mm512_fmadd_ps(*v, va, vb);
        }
    }
    let mut total = _mm512_setzero_ps();
    for v in acc {
        total = _mm512_add_ps(total, v);
    }
    _mm512_reduce_add_ps(total)
}

fn bench(c: &mut Criterion) {
    assert!(
        std::arch::is_x86_feature_detected!("avx512f"),
        "this benchmark measures the AVX-512 path"
    );
    let (x, y) = inputs();
    let mut out = vec![0.0f32; PAIRS * 16];
    let table = dense(&GEOMETRIC_PRODUCT);
    let mut group = c.benchmark_group("geometric_product_1e6_f32");
    group.throughput(Throughput::Elements(PAIRS as u64));
    group.sample_size(20);
    group.bench_function("sparse_kernel", |bench| {
        bench.iter(|| {
            geometric_product_batch(black_box(&x), black_box(&y), &mut out).expect("lengths match")
        })
    });
    group.bench_function("dense_16x16x16", |bench| {
        // SAFETY: AVX-512F support is asserted at the top of this function.
        bench.iter(|| unsafe { dense_product_wide(&table, black_box(&x), black_box(&y), &mut out) })
    });
    group.bench_function("fma_peak_192e6", |bench| {
        // SAFETY: as above. 1e6 iterations x 12 chains x 16 lanes = 192e6 FMAs, one per pair-term.
        bench.iter(|| unsafe { fma_peak(black_box(PAIRS), black_box(0.999_999), black_box(1e-7)) })
    });
    group.finish();
    let cache_pairs = 8192;
    let mut group = c.benchmark_group("geometric_product_8192_f32_in_cache");
    group.throughput(Throughput::Elements(cache_pairs as u64));
    let (xs, ys) = (&x[..cache_pairs * 16], &y[..cache_pairs * 16]);
    group.bench_function("sparse_kernel", |bench| {
        bench.iter(|| {
            geometric_product_batch(black_box(xs), black_box(ys), &mut out[..cache_pairs * 16])
                .expect("lengths match")
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
