//! The plain layers: norms and attention against their definitions, gradients against finite
//! differences in f64.

use baselines::layers::{timestep_embedding, Attention, Norm};
use candle_core::{DType, Device, Tensor};

fn randn(seed: u64, shape: &[usize], dtype: DType) -> Tensor {
    use rand::{Rng, SeedableRng};
    let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let n: usize = shape.iter().product();
    let v: Vec<f64> = (0..n)
        .map(|_| r.sample::<f64, _>(rand_distr::StandardNormal))
        .collect();
    Tensor::from_vec(v, shape, &Device::Cpu)
        .unwrap()
        .to_dtype(dtype)
        .unwrap()
}

#[test]
fn group_norm_standardises_each_group() {
    let store = gatr::ParamStore::new(0);
    let norm = Norm::new(store.var_builder(DType::F64, &Device::Cpu), 12, 3).unwrap();
    let x = randn(1, &[5, 12], DType::F64).affine(3.0, 2.0).unwrap();
    let y = norm.forward(&x).unwrap().to_vec2::<f64>().unwrap();
    for row in &y {
        for g in row.chunks(4) {
            let mean = g.iter().sum::<f64>() / 4.0;
            let var = g.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 4.0;
            assert!(mean.abs() < 1e-12, "mean {mean}");
            assert!((var - 1.0).abs() < 1e-4, "var {var}");
        }
    }
    assert!(Norm::new(store.var_builder(DType::F64, &Device::Cpu).pp("bad"), 10, 3).is_err());
}

/// `softmax(q k^T / sqrt(dh)) v` per head, in plain loops, for one query row.
fn reference_attention(q: &[f64], k: &[Vec<f64>], v: &[Vec<f64>], heads: usize) -> Vec<f64> {
    let dh = q.len() / heads;
    let mut out = vec![0.0; q.len()];
    for h in 0..heads {
        let r = h * dh..(h + 1) * dh;
        let scores: Vec<f64> = k
            .iter()
            .map(|kj| {
                q[r.clone()]
                    .iter()
                    .zip(&kj[r.clone()])
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
                    / (dh as f64).sqrt()
            })
            .collect();
        let m = scores.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let w: Vec<f64> = scores.iter().map(|s| (s - m).exp()).collect();
        let z: f64 = w.iter().sum();
        for (wj, vj) in w.iter().zip(v) {
            for (o, x) in out[r.clone()].iter_mut().zip(&vj[r.clone()]) {
                *o += wj / z * x;
            }
        }
    }
    out
}

fn linear_apply(x: &Tensor, w: &Tensor) -> Vec<Vec<f64>> {
    x.matmul(&w.t().unwrap()).unwrap().to_vec2::<f64>().unwrap()
}

#[test]
fn attention_matches_its_definition_with_shared_and_per_sample_context() {
    let store = gatr::ParamStore::new(3);
    let vb = store.var_builder(DType::F64, &Device::Cpu);
    let (heads, dh, dq, dc, b, m) = (2, 3, 5, 4, 3, 7);
    let att = Attention::new(vb.pp("att"), dq, dc, heads, dh).unwrap();
    let get = |n: &str| {
        store
            .var_map()
            .data()
            .lock()
            .unwrap()
            .get(&format!("att.{n}.weight"))
            .unwrap()
            .as_tensor()
            .clone()
    };
    let bias = store
        .var_map()
        .data()
        .lock()
        .unwrap()
        .get("att.to_out.bias")
        .unwrap()
        .as_tensor()
        .to_vec1::<f64>()
        .unwrap();
    let x = randn(4, &[b, 1, dq], DType::F64);
    let ctx = randn(5, &[1, m, dc], DType::F64);
    let shared = att.forward(&x, &ctx).unwrap();
    let repeated = ctx.broadcast_as((b, m, dc)).unwrap().contiguous().unwrap();
    let per_sample = att.forward(&x, &repeated).unwrap();
    let (s, p) = (
        shared.flatten_all().unwrap().to_vec1::<f64>().unwrap(),
        per_sample.flatten_all().unwrap().to_vec1::<f64>().unwrap(),
    );
    for (a, c) in s.iter().zip(&p) {
        assert!((a - c).abs() < 1e-12, "shared {a} vs repeated {c}");
    }
    let x2 = x.reshape((b, dq)).unwrap();
    let c2 = ctx.reshape((m, dc)).unwrap();
    let q = linear_apply(&x2, &get("to_q"));
    let k = linear_apply(&c2, &get("to_k"));
    let v = linear_apply(&c2, &get("to_v"));
    let wo = get("to_out").to_vec2::<f64>().unwrap();
    for (i, qi) in q.iter().enumerate() {
        let o = reference_attention(qi, &k, &v, heads);
        for (j, wrow) in wo.iter().enumerate() {
            let want = bias[j] + wrow.iter().zip(&o).map(|(a, b)| a * b).sum::<f64>();
            let got = s[i * dq + j];
            assert!(
                (want - got).abs() < 1e-10,
                "row {i} out {j}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn norm_and_attention_gradients_match_finite_differences() {
    let store = gatr::ParamStore::new(7);
    let vb = store.var_builder(DType::F64, &Device::Cpu);
    let norm = Norm::new(vb.pp("norm"), 6, 2).unwrap();
    let att = Attention::new(vb.pp("att"), 6, 6, 2, 3).unwrap();
    let ctx = randn(8, &[1, 4, 6], DType::F64);
    let loss = |x: &Tensor| -> Tensor {
        let h = norm.forward(x).unwrap();
        let a = att.forward(&h, &ctx).unwrap();
        (a.sqr().unwrap().sum_all().unwrap() + (h.sin().unwrap().sum_all().unwrap())).unwrap()
    };
    let x0 = randn(9, &[2, 1, 6], DType::F64);
    let xv = candle_core::Var::from_tensor(&x0).unwrap();
    let grads = loss(xv.as_tensor()).backward().unwrap();
    let g = grads
        .get(xv.as_tensor())
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1::<f64>()
        .unwrap();
    let base = x0.flatten_all().unwrap().to_vec1::<f64>().unwrap();
    let h = 1e-6;
    for i in 0..base.len() {
        let at = |d: f64| {
            let mut v = base.clone();
            v[i] += d;
            let t = Tensor::from_vec(v, (2, 1, 6), &Device::Cpu).unwrap();
            loss(&t).to_scalar::<f64>().unwrap()
        };
        let fd = (at(h) - at(-h)) / (2.0 * h);
        assert!(
            (fd - g[i]).abs() < 1e-6 * (1.0 + fd.abs()),
            "component {i}: autograd {} vs finite difference {fd}",
            g[i]
        );
    }
}

#[test]
fn timestep_embedding_is_cos_sin_of_geometric_frequencies() {
    let e = timestep_embedding(&[0, 7], 8, &Device::Cpu)
        .unwrap()
        .to_vec2::<f32>()
        .unwrap();
    assert_eq!(e[0], vec![1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    for i in 0..4 {
        let w = 10000f64.powf(-(i as f64) / 4.0);
        assert!((e[1][i] as f64 - (7.0 * w).cos()).abs() < 1e-6);
        assert!((e[1][4 + i] as f64 - (7.0 * w).sin()).abs() < 1e-6);
    }
}
