//! Equivariance of every layer and of a 2-block network under random Pin(3,0,1) elements (1 to 4
//! reflections: both parities, rotations, translations): relative error <= 1e-9 in f64 and
//! <= 1e-4 in f32. With symmetry breaking on, the network stays SE(3)-equivariant and is
//! measurably not reflection-equivariant.

mod common;

use candle_core::{DType, Tensor};
use common::{randn, rel_err, rng, transform};
use gatr::{
    gated_gelu, BilinearDims, CrossAttention, CrossAttentionBlock, EquiLayerNorm, EquiLinear, Gatr,
    GatrBlock, GatrConfig, GeometricBilinear, LinearDims, LinearInit, NetDims, ParamStore,
    SelfAttention,
};
use pga::Versor;

/// Multivector outputs (equivariant) and scalar outputs (invariant) of a layer.
type Outputs = (Vec<Tensor>, Vec<Tensor>);

/// The worst relative error of `f(rho x) = rho f(x)` (and invariance of the scalar outputs) over
/// versors with 1, 2, 3 and 4 random reflections (or only the even ones with `spin_only`).
fn equivariance_error(
    f: &dyn Fn(&[Tensor]) -> Outputs,
    mvs: &[Tensor],
    seed: u64,
    spin_only: bool,
) -> f64 {
    let mut r = rng(seed);
    let (mv0, s0) = f(mvs);
    let ks: &[usize] = if spin_only { &[2, 4] } else { &[1, 2, 3, 4] };
    let mut worst: f64 = 0.0;
    for &k in ks {
        let u = Versor::<f64>::random_reflections(&mut r, k);
        let moved: Vec<Tensor> = mvs.iter().map(|t| transform(t, &u)).collect();
        let (mv1, s1) = f(&moved);
        for (a, b) in mv1.iter().zip(&mv0) {
            worst = worst.max(rel_err(a, &transform(b, &u)));
        }
        for (a, b) in s1.iter().zip(&s0) {
            worst = worst.max(rel_err(a, b));
        }
    }
    worst
}

fn tol(dtype: DType) -> f64 {
    if dtype == DType::F64 {
        1e-9
    } else {
        1e-4
    }
}

const DTYPES: [DType; 2] = [DType::F64, DType::F32];

#[test]
fn equi_linear_is_pin_equivariant_with_and_without_scalars() {
    for dtype in DTYPES {
        for in_s in [0, 3] {
            let store = ParamStore::new(11);
            let vb = store.var_builder(dtype, &candle_core::Device::Cpu);
            let layer = EquiLinear::new(
                vb,
                LinearDims {
                    in_mv: 4,
                    out_mv: 5,
                    in_s,
                    out_s: 2,
                },
                LinearInit::Default,
            )
            .unwrap();
            let mut r = rng(12);
            let s = (in_s > 0).then(|| randn(&mut r, &[2, 6, in_s], dtype));
            let x = randn(&mut r, &[2, 6, 4, 16], dtype);
            let f = |m: &[Tensor]| {
                let (a, b) = layer.forward(&m[0], s.as_ref()).unwrap();
                (vec![a], vec![b.unwrap()])
            };
            let err = equivariance_error(&f, &[x], 13, false);
            assert!(err <= tol(dtype), "{dtype:?}, in_s {in_s}: {err}");
        }
    }
}

#[test]
fn a_non_equivariant_map_fails_the_check() {
    // The check itself can fail: the dual J is not equivariant (GATr reference code:
    // `gatr/primitives/dual.py`).
    let mut r = rng(14);
    let x = randn(&mut r, &[3, 16], DType::F64);
    let dual = |m: &[Tensor]| {
        let v = gatr::ops::bilinear::to_multivectors::<f64>(&m[0]).unwrap();
        let out: Vec<f64> = v.iter().flat_map(|mv| *mv.dual().coeffs()).collect();
        (
            vec![Tensor::from_vec(out, m[0].shape(), m[0].device()).unwrap()],
            vec![],
        )
    };
    assert!(equivariance_error(&dual, &[x], 15, false) > 1e-2);
}

#[test]
fn geometric_bilinear_is_pin_equivariant_with_the_data_reference() {
    for dtype in DTYPES {
        let store = ParamStore::new(21);
        let vb = store.var_builder(dtype, &candle_core::Device::Cpu);
        let layer = GeometricBilinear::new(
            vb,
            BilinearDims {
                in_mv: 3,
                out_mv: 4,
                hidden_mv: 6,
                in_s: 2,
                out_s: 3,
            },
        )
        .unwrap();
        let mut r = rng(22);
        let x = randn(&mut r, &[2, 5, 3, 16], dtype);
        let s = randn(&mut r, &[2, 5, 2], dtype);
        let f = |m: &[Tensor]| {
            let reference = gatr::reference::data_reference(&m[0]).unwrap();
            let (a, b) = layer.forward(&m[0], &s, &reference).unwrap();
            (vec![a], vec![b.unwrap()])
        };
        let err = equivariance_error(&f, std::slice::from_ref(&x), 23, false);
        assert!(err <= tol(dtype), "{dtype:?}: {err}");
        // A constant reference keeps SE(3) but loses reflections.
        let canonical = |m: &[Tensor]| {
            let mut e = [0.0f64; 16];
            e[14] = 1.0;
            let reference = Tensor::new(&e, m[0].device())
                .unwrap()
                .to_dtype(dtype)
                .unwrap()
                .reshape((1, 1, 1, 16))
                .unwrap();
            let (a, b) = layer.forward(&m[0], &s, &reference).unwrap();
            (vec![a], vec![b.unwrap()])
        };
        assert!(equivariance_error(&canonical, std::slice::from_ref(&x), 24, true) <= tol(dtype));
        assert!(equivariance_error(&canonical, &[x], 24, false) > 1e-2);
    }
}

#[test]
fn gated_gelu_and_layer_norm_are_pin_equivariant() {
    for dtype in DTYPES {
        let mut r = rng(31);
        let x = randn(&mut r, &[2, 4, 3, 16], dtype);
        let s = randn(&mut r, &[2, 4, 5], dtype);
        let gelu = |m: &[Tensor]| {
            let (a, b) = gated_gelu(&m[0], Some(&s)).unwrap();
            (vec![a], vec![b.unwrap()])
        };
        assert!(equivariance_error(&gelu, std::slice::from_ref(&x), 32, false) <= tol(dtype));
        let norm = |m: &[Tensor]| {
            let (a, b) = EquiLayerNorm::default().forward(&m[0], Some(&s)).unwrap();
            (vec![a], vec![b.unwrap()])
        };
        assert!(equivariance_error(&norm, &[x], 33, false) <= tol(dtype));
    }
}

#[test]
fn layer_norm_matches_the_notes_cross_check() {
    // Channels [P(1, 2, 3), 2 + 2 e1 + 7 e0]: mean <x, x> = 4.5, both scaled by 0.471405.
    let p = pga::embed::point([1.0f64, 2.0, 3.0]);
    let mut q = [0.0f64; 16];
    (q[0], q[2], q[1]) = (2.0, 2.0, 7.0);
    let v: Vec<f64> = p.coeffs().iter().chain(q.iter()).copied().collect();
    let x = Tensor::from_vec(v.clone(), (1, 2, 16), &candle_core::Device::Cpu).unwrap();
    let (y, _) = EquiLayerNorm::default().forward(&x, None).unwrap();
    let y = y.flatten_all().unwrap().to_vec1::<f64>().unwrap();
    let scale = 1.0 / 4.5f64.sqrt();
    assert!((scale - 0.471405).abs() < 1e-6);
    for (a, b) in y.iter().zip(&v) {
        assert!((a - b * scale).abs() < 1e-12, "{a} vs {b} x {scale}");
    }
}

fn config() -> GatrConfig {
    GatrConfig::new(4, 6, 2)
}

#[test]
fn self_and_cross_attention_are_pin_equivariant() {
    for dtype in DTYPES {
        let store = ParamStore::new(41);
        let vb = store.var_builder(dtype, &candle_core::Device::Cpu);
        let cfg = config();
        let sa = SelfAttention::new(vb.pp("sa"), cfg).unwrap();
        let ca = CrossAttention::new(vb.pp("ca"), cfg, 3, 2).unwrap();
        let mut r = rng(42);
        let x = randn(&mut r, &[2, 7, 4, 16], dtype);
        let s = randn(&mut r, &[2, 7, 6], dtype);
        let kv = randn(&mut r, &[1, 5, 3, 16], dtype);
        let kvs = randn(&mut r, &[1, 5, 2], dtype);
        let f = |m: &[Tensor]| {
            let (a, b) = sa.forward(&m[0], &s).unwrap();
            let (c, d) = ca.forward(&m[0], &s, &m[1], &kvs).unwrap();
            (vec![a, c], vec![b, d])
        };
        let err = equivariance_error(&f, &[x, kv], 43, false);
        assert!(err <= tol(dtype), "{dtype:?}: {err}");
    }
}

#[test]
fn attention_prefers_the_near_key() {
    // A query point at the origin attends to a key at distance 1 rather than one at distance 100
    // (as GATr's own tests do): the distance term dominates with unit projections.
    let q = pga::embed::point([0.0f64, 0.0, 0.0]);
    let near = pga::embed::point([1.0f64, 0.0, 0.0]);
    let far = pga::embed::point([100.0f64, 0.0, 0.0]);
    let feats = |m: &pga::Multivector<f64>, query: bool| {
        let t = Tensor::new(m.coeffs(), &candle_core::Device::Cpu).unwrap();
        gatr::attention::distance_features(&t, 1e-3, query)
            .unwrap()
            .to_vec1::<f64>()
            .unwrap()
    };
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let (fq, fn_, ff) = (feats(&q, true), feats(&near, false), feats(&far, false));
    assert!((dot(&fq, &fn_) + 1.0 / (1.0 + 1e-3f64).powi(4)).abs() < 1e-9);
    assert!(dot(&fq, &ff) < -9000.0);
}

#[test]
fn distance_features_match_the_notes_cross_check() {
    let p = pga::embed::point([1.0f64, 2.0, 3.0]);
    let t = Tensor::new(p.coeffs(), &candle_core::Device::Cpu).unwrap();
    let phi = gatr::attention::distance_features(&t, 1e-3, true)
        .unwrap()
        .to_vec1::<f64>()
        .unwrap();
    let expected = [13.972042, 0.998003, -2.994009, 1.996006, -0.998003];
    assert!(
        phi.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-6),
        "{phi:?}"
    );
}

#[test]
fn blocks_are_pin_equivariant() {
    for dtype in DTYPES {
        let store = ParamStore::new(51);
        let vb = store.var_builder(dtype, &candle_core::Device::Cpu);
        let cfg = config();
        let block = GatrBlock::new(vb.pp("b"), cfg).unwrap();
        let cross = CrossAttentionBlock::new(vb.pp("c"), cfg, 4, 6).unwrap();
        let mut r = rng(52);
        let x = randn(&mut r, &[2, 6, 4, 16], dtype);
        let s = randn(&mut r, &[2, 6, 6], dtype);
        let kv = randn(&mut r, &[1, 5, 4, 16], dtype);
        let kvs = randn(&mut r, &[1, 5, 6], dtype);
        let f = |m: &[Tensor]| {
            let reference = gatr::reference::data_reference(&m[0]).unwrap();
            let (a, b) = block.forward(&m[0], &s, &reference).unwrap();
            let (c, d) = cross.forward(&m[0], &s, &m[1], &kvs, &reference).unwrap();
            (vec![a, c], vec![b, d])
        };
        let err = equivariance_error(&f, &[x, kv], 53, false);
        assert!(err <= tol(dtype), "{dtype:?}: {err}");
    }
}

fn network(dtype: DType, symmetry_breaking: bool) -> Gatr {
    let store = ParamStore::new(61);
    let vb = store.var_builder(dtype, &candle_core::Device::Cpu);
    Gatr::new(
        vb,
        config(),
        NetDims {
            in_mv: 2,
            in_s: 1,
            out_mv: 3,
            out_s: 2,
        },
        2,
        symmetry_breaking,
    )
    .unwrap()
}

fn network_error(net: &Gatr, dtype: DType, spin_only: bool) -> f64 {
    let mut r = rng(62);
    let x = randn(&mut r, &[2, 8, 2, 16], dtype);
    let s = randn(&mut r, &[2, 8, 1], dtype);
    let f = |m: &[Tensor]| {
        let (a, b) = net.forward(&m[0], Some(&s)).unwrap();
        (vec![a], vec![b.unwrap()])
    };
    equivariance_error(&f, &[x], 63, spin_only)
}

#[test]
fn a_two_block_network_is_pin_equivariant() {
    for dtype in DTYPES {
        let err = network_error(&network(dtype, false), dtype, false);
        assert!(err <= tol(dtype), "{dtype:?}: {err}");
    }
}

#[test]
fn symmetry_breaking_keeps_se3_and_breaks_reflections() {
    for dtype in DTYPES {
        let net = network(dtype, true);
        let err = network_error(&net, dtype, true);
        assert!(err <= tol(dtype), "{dtype:?}: SE(3) error {err}");
        let err = network_error(&net, dtype, false);
        assert!(
            err > 1e-2,
            "{dtype:?}: the mirrored input should give a different output, error {err}"
        );
    }
}

#[test]
fn layers_reject_bad_shapes_with_named_errors() {
    let store = ParamStore::new(71);
    let vb = store.var_builder(DType::F64, &candle_core::Device::Cpu);
    let layer = EquiLinear::new(
        vb.pp("l"),
        LinearDims {
            in_mv: 4,
            out_mv: 5,
            in_s: 3,
            out_s: 2,
        },
        LinearInit::Default,
    )
    .unwrap();
    let mut r = rng(72);
    let e = layer
        .forward(&randn(&mut r, &[2, 3, 16], DType::F64), None)
        .unwrap_err();
    assert!(
        e.to_string().contains("EquiLinear") && e.to_string().contains("[2, 3, 16]"),
        "{e}"
    );
    let e = layer
        .forward(&randn(&mut r, &[2, 4, 16], DType::F64), None)
        .unwrap_err();
    assert!(e.to_string().contains("scalar"), "{e}");
    let e = layer
        .forward(
            &randn(&mut r, &[2, 4, 16], DType::F32),
            Some(&randn(&mut r, &[2, 3], DType::F32)),
        )
        .unwrap_err();
    assert!(e.to_string().contains("dtypes differ"), "{e}");
    let sa = SelfAttention::new(vb.pp("sa"), config()).unwrap();
    let e = sa
        .forward(
            &randn(&mut r, &[7, 4, 16], DType::F64),
            &randn(&mut r, &[7, 6], DType::F64),
        )
        .unwrap_err();
    assert!(e.to_string().contains("SelfAttention"), "{e}");
    assert!(GeometricBilinear::new(
        vb.pp("g"),
        BilinearDims {
            in_mv: 2,
            out_mv: 2,
            hidden_mv: 3,
            in_s: 1,
            out_s: 1
        }
    )
    .is_err());
}
