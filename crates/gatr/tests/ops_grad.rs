//! Custom-op backward passes against central finite differences in f64 (relative error <= 1e-6),
//! and forwards against the plain `pga` references.

mod common;

use candle_core::{DType, Tensor};
use common::{fd_check, randn, rel_err, rng};
use gatr::ops::{attention::attention, bilinear, linear::equi_linear_expanded};

#[test]
fn geometric_product_matches_pga_and_its_backward_matches_finite_differences() {
    let mut r = rng(1);
    let x = randn(&mut r, &[3, 5, 16], DType::F64);
    let y = randn(&mut r, &[3, 5, 16], DType::F64);
    let out =
        bilinear::to_multivectors::<f64>(&bilinear::geometric_product(&x, &y).unwrap()).unwrap();
    let (xs, ys) = (
        bilinear::to_multivectors::<f64>(&x).unwrap(),
        bilinear::to_multivectors::<f64>(&y).unwrap(),
    );
    for ((o, a), b) in out.iter().zip(&xs).zip(&ys) {
        let reference = a.geometric_product(b);
        assert!((0..16).all(|i| (o[i] - reference[i]).abs() < 1e-12));
    }
    let err = fd_check(
        &|t| bilinear::geometric_product(&t[0], &t[1]),
        &[x, y],
        240,
        2,
    );
    assert!(
        err <= 1e-6,
        "geometric product backward: relative error {err}"
    );
}

#[test]
fn join_kernel_matches_pga_and_its_backward_matches_finite_differences() {
    let mut r = rng(3);
    let x = randn(&mut r, &[2, 7, 16], DType::F64);
    let y = randn(&mut r, &[2, 7, 16], DType::F64);
    let out = bilinear::to_multivectors::<f64>(&bilinear::join_kernel(&x, &y).unwrap()).unwrap();
    let (xs, ys) = (
        bilinear::to_multivectors::<f64>(&x).unwrap(),
        bilinear::to_multivectors::<f64>(&y).unwrap(),
    );
    for ((o, a), b) in out.iter().zip(&xs).zip(&ys) {
        let reference = a.join_kernel(b);
        assert!((0..16).all(|i| (o[i] - reference[i]).abs() < 1e-12));
    }
    let err = fd_check(&|t| bilinear::join_kernel(&t[0], &t[1]), &[x, y], 240, 4);
    assert!(err <= 1e-6, "join backward: relative error {err}");
}

#[test]
fn bilinear_ops_reject_bad_inputs() {
    let mut r = rng(5);
    let x = randn(&mut r, &[3, 16], DType::F64);
    let e = bilinear::geometric_product(&x, &randn(&mut r, &[4, 16], DType::F64)).unwrap_err();
    assert!(e.to_string().contains("geometric product"), "{e}");
    let e = bilinear::join_kernel(&x, &x.to_dtype(DType::F32).unwrap()).unwrap_err();
    assert!(e.to_string().contains("dtypes differ"), "{e}");
    let bad = randn(&mut r, &[3, 15], DType::F64);
    assert!(bilinear::geometric_product(&bad, &bad).is_err());
    let ints = Tensor::zeros((2, 16), DType::U32, &candle_core::Device::Cpu).unwrap();
    assert!(bilinear::geometric_product(&ints, &ints).is_err());
}

#[test]
fn sparse_linear_op_matches_the_dense_basis_and_its_backward_matches_finite_differences() {
    let mut r = rng(6);
    let (t, cin, cout) = (70, 3, 2);
    let x = randn(&mut r, &[t, cin, 16], DType::F64);
    let w = randn(&mut r, &[cout, cin, 9], DType::F64);
    let add0 = randn(&mut r, &[t, cout], DType::F64);
    let m = gatr::ops::linear::expansion(DType::F64, &candle_core::Device::Cpu).unwrap();
    let expand = |w: &Tensor| {
        w.reshape((cout * cin, 9))?
            .matmul(&m)?
            .reshape((cout, cin, 32))
    };
    let de = expand(&w).unwrap();
    let out = equi_linear_expanded(&x, &de, &add0).unwrap();
    // Dense reference: out[t, y, i] = sum_x sum_a w[y, x, a] B_a[i, j] x[t, x, j] + add0 on i = 0.
    let basis = pga::equivariant::linear_basis::<f64>();
    let (xv, wv, av) = (
        x.flatten_all().unwrap().to_vec1::<f64>().unwrap(),
        w.flatten_all().unwrap().to_vec1::<f64>().unwrap(),
        add0.flatten_all().unwrap().to_vec1::<f64>().unwrap(),
    );
    let mut reference = vec![0.0; t * cout * 16];
    for tt in 0..t {
        for y in 0..cout {
            for xc in 0..cin {
                for (a, map) in basis.iter().enumerate() {
                    for i in 0..16 {
                        for j in 0..16 {
                            reference[(tt * cout + y) * 16 + i] += wv[(y * cin + xc) * 9 + a]
                                * map[i][j]
                                * xv[(tt * cin + xc) * 16 + j];
                        }
                    }
                }
            }
            reference[(tt * cout + y) * 16] += av[tt * cout + y];
        }
    }
    let reference = Tensor::from_vec(reference, (t, cout, 16), &candle_core::Device::Cpu).unwrap();
    assert!(rel_err(&out, &reference) < 1e-13);
    let err = fd_check(
        &|v| equi_linear_expanded(&v[0], &expand(&v[1])?, &v[2]),
        &[x, w, add0],
        200,
        7,
    );
    assert!(err <= 1e-6, "linear backward: relative error {err}");
}

#[test]
fn attention_op_matches_softmax_attention_and_its_backward_matches_finite_differences() {
    let mut r = rng(8);
    // 70 queries: two query blocks, the second partial.
    let (g, nq, nk, d, dv) = (3, 70, 9, 5, 6);
    let q = randn(&mut r, &[g, nq, d], DType::F64);
    let k = randn(&mut r, &[g, nk, d], DType::F64);
    let v = randn(&mut r, &[g, nk, dv], DType::F64);
    let scale = 0.37;
    let out = attention(&q, &k, &v, scale).unwrap();
    let logits = (q.matmul(&k.t().unwrap()).unwrap() * scale).unwrap();
    let p = candle_nn::ops::softmax_last_dim(&logits).unwrap();
    let reference = p.matmul(&v).unwrap();
    assert!(rel_err(&out, &reference) < 1e-13);
    let err = fd_check(
        &|t| attention(&t[0], &t[1], &t[2], scale),
        &[q, k, v],
        150,
        9,
    );
    assert!(err <= 1e-6, "attention backward: relative error {err}");
}

/// Half the keys 700 below the rest in every row: the op cuts their probabilities (`~e^-700`)
/// to 0 (`z - max <` `Scalar::SOFTMAX_CUTOFF`, -640 in `f64`, -64 in `f32`, the same code),
/// and the output and every gradient stay at the composed softmax that keeps all terms.
#[test]
fn attention_op_cuts_negligible_probabilities_without_changing_results() {
    let mut r = rng(11);
    let (g, nq, nk, d, dv) = (2, 9, 40, 6, 5);
    // Component 0 of every query is 1, of the first half of the keys 0, of the rest -700.
    let with_first = |t: Tensor, first: &dyn Fn(usize) -> f64| {
        let mut x = t.flatten_all().unwrap().to_vec1::<f64>().unwrap();
        x.chunks_exact_mut(d)
            .enumerate()
            .for_each(|(i, row)| row[0] = first(i));
        let x = Tensor::from_vec(x, t.shape(), t.device()).unwrap();
        candle_core::Var::from_tensor(&x).unwrap()
    };
    let q = with_first(randn(&mut r, &[g, nq, d], DType::F64), &|_| 1.0);
    let k = with_first(randn(&mut r, &[g, nk, d], DType::F64), &|j| {
        if j % nk < nk / 2 {
            0.0
        } else {
            -700.0
        }
    });
    let v = candle_core::Var::from_tensor(&randn(&mut r, &[g, nk, dv], DType::F64)).unwrap();
    let probe = randn(&mut r, &[g, nq, dv], DType::F64);
    let out = attention(&q, &k, &v, 1.0).unwrap();
    let logits = q.matmul(&k.t().unwrap()).unwrap();
    let lowest = (logits.min_keepdim(2).unwrap() - logits.max_keepdim(2).unwrap())
        .unwrap()
        .max_all()
        .unwrap()
        .to_scalar::<f64>()
        .unwrap();
    assert!(
        (-740.0..-640.0).contains(&lowest),
        "the test needs cut, representable terms in every row, lowest {lowest}"
    );
    let e = logits
        .broadcast_sub(&logits.max_keepdim(2).unwrap().detach())
        .and_then(|z| z.exp())
        .unwrap();
    let p = e.broadcast_div(&e.sum_keepdim(2).unwrap()).unwrap();
    let reference = p.matmul(&v).unwrap();
    assert!(rel_err(&out, &reference) < 1e-12);
    let grads = (out * &probe)
        .unwrap()
        .sum_all()
        .unwrap()
        .backward()
        .unwrap();
    let ref_grads = (reference * &probe)
        .unwrap()
        .sum_all()
        .unwrap()
        .backward()
        .unwrap();
    for (name, t) in [("q", &q), ("k", &k), ("v", &v)] {
        let err = rel_err(grads.get(t).unwrap(), ref_grads.get(t).unwrap());
        assert!(err < 1e-10, "gradient of {name}: relative error {err}");
    }
}

#[test]
fn attention_op_rejects_mismatched_shapes() {
    let mut r = rng(10);
    let q = randn(&mut r, &[2, 4, 5], DType::F64);
    let k = randn(&mut r, &[2, 3, 6], DType::F64);
    let e = attention(&q, &k, &k, 1.0).unwrap_err();
    assert!(e.to_string().contains("attention"), "{e}");
}

/// The blocked backward kernels (4 tokens, 4 input channels and 64-token tiles at a time, plus
/// remainders) against autograd through the dense form `out[t, y] = sum_x W[y, x] x[t, x]`,
/// `W[y, x] = sum_a w[y, x, a] B_a`, on every gradient entry, and against finite differences.
#[test]
fn sparse_linear_backward_matches_dense_autograd_on_every_entry() {
    let mut r = rng(9);
    let (t, cin, cout) = (131, 9, 3);
    let dev = candle_core::Device::Cpu;
    let x = candle_core::Var::from_tensor(&randn(&mut r, &[t, cin, 16], DType::F64)).unwrap();
    let w = candle_core::Var::from_tensor(&randn(&mut r, &[cout, cin, 9], DType::F64)).unwrap();
    let add0 = candle_core::Var::from_tensor(&randn(&mut r, &[t, cout], DType::F64)).unwrap();
    let probe = randn(&mut r, &[t, cout, 16], DType::F64);
    let m = gatr::ops::linear::expansion(DType::F64, &dev).unwrap();
    let expanded = w
        .reshape((cout * cin, 9))
        .and_then(|v| v.matmul(&m))
        .and_then(|v| v.reshape((cout, cin, 32)))
        .unwrap();
    let out = equi_linear_expanded(&x, &expanded, &add0).unwrap();
    let sparse = (out * &probe)
        .unwrap()
        .sum_all()
        .unwrap()
        .backward()
        .unwrap();
    let basis: Vec<f64> = pga::equivariant::linear_basis::<f64>()
        .iter()
        .flat_map(|map| map.iter().flatten().copied().collect::<Vec<_>>())
        .collect();
    let basis = Tensor::from_vec(basis, (9, 256), &dev).unwrap();
    // W as [(x, j), (y, i)].
    let dense = w
        .reshape((cout * cin, 9))
        .and_then(|v| v.matmul(&basis))
        .and_then(|v| v.reshape((cout, cin, 16, 16)))
        .and_then(|v| v.permute((1, 3, 0, 2)))
        .and_then(|v| v.reshape((cin * 16, cout * 16)))
        .unwrap();
    let mut e0 = vec![0.0f64; 16];
    e0[0] = 1.0;
    let e0 = Tensor::from_vec(e0, (1, 1, 16), &dev).unwrap();
    let reference = x
        .reshape((t, cin * 16))
        .and_then(|v| v.matmul(&dense))
        .and_then(|v| v.reshape((t, cout, 16)))
        .and_then(|v| v + add0.unsqueeze(2)?.broadcast_mul(&e0)?)
        .unwrap();
    let autograd = (reference * &probe)
        .unwrap()
        .sum_all()
        .unwrap()
        .backward()
        .unwrap();
    for (name, v) in [("x", &x), ("w", &w), ("add0", &add0)] {
        let (a, b) = (sparse.get(v).unwrap(), autograd.get(v).unwrap());
        let err = rel_err(a, b);
        assert!(err < 1e-12, "gradient of {name}: relative error {err}");
    }
    let err = fd_check(
        &|v| equi_linear_expanded(&v[0], &expand_weights(&v[1], &m)?, &v[2]),
        &[
            x.as_tensor().clone(),
            w.as_tensor().clone(),
            add0.as_tensor().clone(),
        ],
        200,
        10,
    );
    assert!(err <= 1e-6, "linear backward: relative error {err}");
}

fn expand_weights(w: &Tensor, m: &Tensor) -> candle_core::Result<Tensor> {
    let (cout, cin, _) = w.dims3()?;
    w.reshape((cout * cin, 9))?
        .matmul(m)?
        .reshape((cout, cin, 32))
}
