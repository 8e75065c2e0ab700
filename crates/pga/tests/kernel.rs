//! The batched SIMD kernels agree with the scalar products, on every batch size (full blocks and
//! tails), in f32 and f64, and refuse mismatched lengths.

use pga::kernel::{bilinear_batch, geometric_product_batch, Product};
use pga::{Multivector, PgaError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn reference(product: Product, a: &Multivector<f64>, b: &Multivector<f64>) -> Multivector<f64> {
    match product {
        Product::Geometric => a.geometric_product(b),
        Product::Outer => a.outer(b),
        Product::JoinKernel => a.join_kernel(b),
    }
}

fn random_batch(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    (0..n * 16).map(|_| rng.random_range(-2.0..2.0)).collect()
}

#[test]
fn batch_matches_scalar_products() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for product in [Product::Geometric, Product::Outer, Product::JoinKernel] {
        for n in [0, 1, 3, 7, 8, 15, 16, 17, 33, 100] {
            let (x, y) = (random_batch(&mut rng, n), random_batch(&mut rng, n));
            let mut out64 = vec![f64::NAN; n * 16];
            bilinear_batch(product, &x, &y, &mut out64).unwrap();
            let (x32, y32): (Vec<f32>, Vec<f32>) = (
                x.iter().map(|v| *v as f32).collect(),
                y.iter().map(|v| *v as f32).collect(),
            );
            let mut out32 = vec![f32::NAN; n * 16];
            bilinear_batch(product, &x32, &y32, &mut out32).unwrap();
            for b in 0..n {
                let a = Multivector::from_slice(&x[b * 16..(b + 1) * 16]).unwrap();
                let c = Multivector::from_slice(&y[b * 16..(b + 1) * 16]).unwrap();
                let want = reference(product, &a, &c);
                for i in 0..16 {
                    let (g64, g32) = (out64[b * 16 + i], f64::from(out32[b * 16 + i]));
                    assert!(
                        (g64 - want[i]).abs() < 1e-12,
                        "{product:?} n={n} b={b} i={i}: {g64} vs {}",
                        want[i]
                    );
                    assert!(
                        (g32 - want[i]).abs() < 1e-4,
                        "{product:?} f32 n={n} b={b} i={i}: {g32} vs {}",
                        want[i]
                    );
                }
            }
        }
    }
}

#[test]
fn batch_lengths_are_checked() {
    let x = vec![0.0f32; 32];
    let mut out = vec![0.0f32; 32];
    let err = geometric_product_batch(&x, &x[..16], &mut out).unwrap_err();
    assert_eq!(
        err,
        PgaError::Mismatch {
            what: "batched geometric product",
            left: 32,
            right: 16
        }
    );
    let err = geometric_product_batch(&x[..17], &x[..17], &mut out[..17]).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("batched geometric product: expected 32 values, got 17"),
        "{err}"
    );
    let err = geometric_product_batch(&x, &x, &mut out[..16]).unwrap_err();
    assert!(matches!(err, PgaError::Mismatch { .. }));
}

#[test]
fn batch_propagates_nan() {
    let mut x = vec![0.0f32; 16 * 20];
    let y = vec![1.0f32; 16 * 20];
    x[16 * 19] = f32::NAN;
    let mut out = vec![0.0f32; 16 * 20];
    geometric_product_batch(&x, &y, &mut out).unwrap();
    assert!(
        out[16 * 19..].iter().all(|v| v.is_nan()),
        "the NaN scalar reaches every component"
    );
    assert!(
        out[..16 * 19].iter().all(|v| *v == 0.0),
        "other multivectors are untouched"
    );
}
