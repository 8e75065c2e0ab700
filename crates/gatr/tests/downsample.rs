//! Down-sampling: invariant to the order of the input points, E(3)-equivariant, deterministic by
//! seed, and max-pooling by the scalar component.

mod common;

use candle_core::{DType, Device, Tensor, Var};
use common::{randn, rel_err, rng, transform};
use gatr::downsample::{downsample, positions_tensor, DownsampleConfig, FpsStart};
use pga::Versor;
use rand::seq::SliceRandom;

const CFG: DownsampleConfig = DownsampleConfig {
    samples: 40,
    neighbours: 8,
    start: FpsStart::FarthestFromCentroid,
};

fn cloud(seed: u64, n: usize) -> (Vec<[f64; 3]>, Tensor, Tensor) {
    let mut r = rng(seed);
    let pts = randn(&mut r, &[n, 3], DType::F64)
        .to_vec2::<f64>()
        .unwrap()
        .into_iter()
        .map(|v| [v[0], v[1], v[2]])
        .collect();
    (
        pts,
        randn(&mut r, &[1, n, 3, 16], DType::F64),
        randn(&mut r, &[1, n, 4], DType::F64),
    )
}

fn permute_rows(t: &Tensor, perm: &[usize]) -> Tensor {
    let idx = Tensor::from_vec(
        perm.iter().map(|&i| i as u32).collect::<Vec<_>>(),
        perm.len(),
        &Device::Cpu,
    )
    .unwrap();
    t.index_select(&idx, 1).unwrap()
}

#[test]
fn downsampling_is_invariant_to_the_order_of_the_points() {
    let (pts, mv, s) = cloud(1, 200);
    let pos = positions_tensor(&[pts], DType::F64, &Device::Cpu).unwrap();
    let a = downsample(&pos, &mv, &s, CFG).unwrap();
    let mut perm: Vec<usize> = (0..200).collect();
    perm.shuffle(&mut rng(2));
    let b = downsample(
        &permute_rows(&pos, &perm),
        &permute_rows(&mv, &perm),
        &permute_rows(&s, &perm),
        CFG,
    )
    .unwrap();
    assert_eq!(a.mv.dims(), &[1, 40, 3, 16]);
    assert_eq!(rel_err(&b.mv, &a.mv), 0.0);
    assert_eq!(rel_err(&b.s, &a.s), 0.0);
    assert_eq!(rel_err(&b.positions, &a.positions), 0.0);
    assert_eq!(
        b.indices[0].iter().map(|&i| perm[i]).collect::<Vec<_>>(),
        a.indices[0]
    );
}

#[test]
fn downsampling_is_equivariant_to_rotations_translations_and_reflections() {
    let (pts, mv, s) = cloud(3, 150);
    let pos = positions_tensor(std::slice::from_ref(&pts), DType::F64, &Device::Cpu).unwrap();
    let a = downsample(&pos, &mv, &s, CFG).unwrap();
    let mut r = rng(4);
    for k in 1..=4 {
        let u = Versor::<f64>::random_reflections(&mut r, k);
        let moved: Vec<[f64; 3]> = pts.iter().map(|p| u.apply_point(*p)).collect();
        let pos_u = positions_tensor(&[moved], DType::F64, &Device::Cpu).unwrap();
        let b = downsample(&pos_u, &transform(&mv, &u), &s, CFG).unwrap();
        assert_eq!(b.indices, a.indices, "{k} reflections: a different sample");
        assert!(rel_err(&b.mv, &transform(&a.mv, &u)) < 1e-12);
        assert_eq!(rel_err(&b.s, &a.s), 0.0);
        let expected: Vec<[f64; 3]> = a.indices[0]
            .iter()
            .map(|&i| u.apply_point(pts[i]))
            .collect();
        assert!(
            rel_err(
                &b.positions,
                &positions_tensor(&[expected], DType::F64, &Device::Cpu).unwrap()
            ) < 1e-12
        );
    }
}

#[test]
fn seeded_sampling_is_deterministic_by_seed() {
    let (pts, mv, s) = cloud(5, 120);
    let pos = positions_tensor(&[pts], DType::F32, &Device::Cpu).unwrap();
    let (mv, s) = (
        mv.to_dtype(DType::F32).unwrap(),
        s.to_dtype(DType::F32).unwrap(),
    );
    let cfg = |seed| DownsampleConfig {
        start: FpsStart::Seeded(seed),
        ..CFG
    };
    let a = downsample(&pos, &mv, &s, cfg(7)).unwrap();
    let b = downsample(&pos, &mv, &s, cfg(7)).unwrap();
    assert_eq!(a.indices, b.indices);
    assert_eq!(rel_err(&a.mv, &b.mv), 0.0);
    let c = downsample(&pos, &mv, &s, cfg(8)).unwrap();
    assert_ne!(a.indices, c.indices);
}

#[test]
fn pooling_keeps_the_multivector_with_the_largest_scalar_and_routes_gradients_to_it() {
    let pts = vec![[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [5.0, 0.0, 0.0]];
    let pos = positions_tensor(&[pts], DType::F64, &Device::Cpu).unwrap();
    let mut v = vec![0.0f64; 3 * 16];
    (v[0], v[16], v[32]) = (1.0, 2.0, 9.0);
    v[17] = 4.0;
    let mv = Var::from_tensor(&Tensor::from_vec(v, (1, 3, 1, 16), &Device::Cpu).unwrap()).unwrap();
    let s = Tensor::from_vec(vec![3.0f64, -1.0, 0.5], (1, 3, 1), &Device::Cpu).unwrap();
    let cfg = DownsampleConfig {
        samples: 2,
        neighbours: 2,
        start: FpsStart::FarthestFromCentroid,
    };
    let out = downsample(&pos, mv.as_tensor(), &s, cfg).unwrap();
    // FPS: the far point 2 first, then point 0. Neighbourhoods {2, 1} and {0, 1}: the multivector
    // scalars 9 > 2 and 2 > 1 keep points 2 and 1; the scalar channel keeps max(0.5, -1), max(3, -1).
    assert_eq!(out.indices, vec![vec![2, 0]]);
    let o = out.mv.flatten_all().unwrap().to_vec1::<f64>().unwrap();
    assert_eq!((o[0], o[16], o[17]), (9.0, 2.0, 4.0));
    assert_eq!(
        out.s.flatten_all().unwrap().to_vec1::<f64>().unwrap(),
        vec![0.5, 3.0]
    );
    let g = out.mv.sum_all().unwrap().backward().unwrap();
    let g = g
        .get(mv.as_tensor())
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1::<f64>()
        .unwrap();
    assert!(g[..16].iter().all(|&x| x == 0.0) && g[16..].iter().all(|&x| x == 1.0));
}

#[test]
fn downsampling_rejects_bad_arguments() {
    let (pts, mv, s) = cloud(9, 10);
    let pos = positions_tensor(&[pts], DType::F64, &Device::Cpu).unwrap();
    let e = downsample(&pos, &mv, &s, DownsampleConfig { samples: 11, ..CFG }).unwrap_err();
    assert!(e.to_string().contains("downsample"), "{e}");
    assert!(downsample(
        &pos,
        &mv.narrow(1, 0, 9).unwrap(),
        &s,
        DownsampleConfig { samples: 5, ..CFG }
    )
    .is_err());
}
