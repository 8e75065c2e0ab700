//! Shared helpers of the integration tests: seeded random tensors, group actions on tensors,
//! relative errors and central finite differences.
#![allow(dead_code)]

use candle_core::{DType, Device, Result, Tensor, Var};
use pga::{Multivector, Versor};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Standard-normal tensor of `shape` in `dtype`.
pub fn randn(rng: &mut ChaCha8Rng, shape: &[usize], dtype: DType) -> Tensor {
    let n: usize = shape.iter().product();
    let v: Vec<f64> = (0..n)
        .map(|_| rng.sample(rand_distr::StandardNormal))
        .collect();
    Tensor::from_vec(v, shape, &Device::Cpu)
        .unwrap()
        .to_dtype(dtype)
        .unwrap()
}

/// Applies the versor's twisted sandwich to every multivector of a `[..., 16]` tensor (in f64).
pub fn transform(t: &Tensor, u: &Versor<f64>) -> Tensor {
    let dtype = t.dtype();
    let v = t
        .to_dtype(DType::F64)
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1::<f64>()
        .unwrap();
    let out: Vec<f64> = v
        .chunks_exact(16)
        .flat_map(|c| {
            *u.apply(&Multivector(core::array::from_fn(|i| c[i])))
                .coeffs()
        })
        .collect();
    Tensor::from_vec(out, t.shape(), &Device::Cpu)
        .unwrap()
        .to_dtype(dtype)
        .unwrap()
}

/// `|a - b| / |b|` in the Frobenius norm.
pub fn rel_err(a: &Tensor, b: &Tensor) -> f64 {
    let a = a
        .to_dtype(DType::F64)
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1::<f64>()
        .unwrap();
    let b = b
        .to_dtype(DType::F64)
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1::<f64>()
        .unwrap();
    assert_eq!(a.len(), b.len());
    let num: f64 = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt();
    let den: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt();
    assert!(den > 0.0, "reference is zero");
    num / den
}

/// Checks the gradients of `sum(f(inputs) . w)` (`w` random) against central finite
/// differences at up to `samples` coordinates per input; returns the worst relative error
/// `|fd - analytic| / |analytic|` over the sampled coordinates of each input.
pub fn fd_check(
    f: &dyn Fn(&[Tensor]) -> Result<Tensor>,
    inputs: &[Tensor],
    samples: usize,
    seed: u64,
) -> f64 {
    let mut r = rng(seed);
    let vars: Vec<Var> = inputs
        .iter()
        .map(|t| Var::from_tensor(t).unwrap())
        .collect();
    let ts: Vec<Tensor> = vars.iter().map(|v| v.as_tensor().clone()).collect();
    let out = f(&ts).unwrap();
    let w = randn(&mut r, out.dims(), DType::F64);
    let loss = |xs: &[Tensor]| -> f64 {
        (f(xs).unwrap() * &w)
            .unwrap()
            .sum_all()
            .unwrap()
            .to_scalar::<f64>()
            .unwrap()
    };
    let grads = (out * &w).unwrap().sum_all().unwrap().backward().unwrap();
    let h = 1e-5;
    let mut worst: f64 = 0.0;
    for (i, v) in vars.iter().enumerate() {
        let g = grads.get(v.as_tensor()).expect("input has a gradient");
        let g = g.flatten_all().unwrap().to_vec1::<f64>().unwrap();
        let x0 = inputs[i].flatten_all().unwrap().to_vec1::<f64>().unwrap();
        let n = x0.len();
        let idx: Vec<usize> = if n <= samples {
            (0..n).collect()
        } else {
            (0..samples).map(|_| r.random_range(0..n)).collect()
        };
        let (mut num, mut den) = (0.0, 0.0);
        for &j in &idx {
            let at = |d: f64| {
                let mut x = x0.clone();
                x[j] += d;
                let mut xs = inputs.to_vec();
                xs[i] = Tensor::from_vec(x, inputs[i].shape(), &Device::Cpu).unwrap();
                loss(&xs)
            };
            let fd = (at(h) - at(-h)) / (2.0 * h);
            num += (fd - g[j]) * (fd - g[j]);
            den += g[j] * g[j];
        }
        assert!(den > 0.0, "input {i}: the sampled gradient is zero");
        worst = worst.max((num / den).sqrt());
    }
    worst
}
