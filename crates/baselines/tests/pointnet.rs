//! PointNet++ grouping against a brute-force ball query, and the encoder's shapes.

mod common;

use baselines::pointnet::{group, PointNetEncoder, SetAbstractionConfig};
use candle_core::{DType, Device};

fn cloud(seed: u64, n: usize) -> Vec<[f32; 3]> {
    common::cloud(&mut common::rng(seed), n, [0.0; 3])
        .into_iter()
        .map(|p| p.map(|v| (v * 10.0) as f32))
        .collect()
}

fn d2(a: [f32; 3], b: [f32; 3]) -> f32 {
    (0..3).map(|i| (a[i] - b[i]) * (a[i] - b[i])).sum()
}

#[test]
fn groups_are_the_nearest_points_inside_the_ball_padded_with_the_centre() {
    let pts = cloud(1, 300);
    let (m, k, r) = (40, 9, 0.25f32);
    let g = group(&pts, m, k, r).unwrap();
    assert_eq!(g.centres, geom::fps(&pts, m, 0).unwrap());
    assert_eq!(g.neighbours.len(), m * k);
    for (row, &c) in g.neighbours.chunks_exact(k).zip(&g.centres) {
        // brute force: indices sorted by distance, the first k, those outside the ball -> centre
        let mut order: Vec<usize> = (0..pts.len()).collect();
        order.sort_by(|&a, &b| d2(pts[a], pts[c]).total_cmp(&d2(pts[b], pts[c])));
        let inside: Vec<usize> = order[..k]
            .iter()
            .copied()
            .filter(|&j| d2(pts[j], pts[c]) <= r * r)
            .collect();
        let mut got: Vec<usize> = row.iter().copied().filter(|&j| j != c).collect();
        let mut want: Vec<usize> = inside.iter().copied().filter(|&j| j != c).collect();
        got.sort();
        want.sort();
        assert_eq!(got, want, "centre {c}");
        assert_eq!(row.iter().filter(|&&j| j == c).count(), k - want.len());
    }
    // all points kept in order when M equals the input count
    let all = group(&pts, pts.len(), 4, r).unwrap();
    assert_eq!(all.centres, (0..pts.len()).collect::<Vec<_>>());
    assert!(group(&pts, 301, 4, r).is_err());
}

#[test]
fn encoder_gives_one_token_per_last_level_centre() {
    let levels = vec![
        SetAbstractionConfig {
            centres: 64,
            neighbours: 8,
            radius: 0.05,
            mlp: vec![8, 16],
        },
        SetAbstractionConfig {
            centres: 16,
            neighbours: 4,
            radius: 0.1,
            mlp: vec![24],
        },
    ];
    let store = gatr::ParamStore::new(0);
    let enc = PointNetEncoder::new(
        store.var_builder(DType::F32, &Device::Cpu),
        &levels,
        256,
        0.1,
    )
    .unwrap();
    let ctx = enc.forward(&cloud(2, 256), &Device::Cpu).unwrap();
    assert_eq!(ctx.tokens.dims(), &[1, 16, 24]);
    assert_eq!(ctx.centres.len(), 16);
    let err = enc.forward(&cloud(2, 100), &Device::Cpu).unwrap_err();
    assert!(err.to_string().contains("at least 256 points"), "{err}");
    let bad = vec![SetAbstractionConfig {
        centres: 300,
        ..levels[0].clone()
    }];
    assert!(PointNetEncoder::new(
        store.var_builder(DType::F32, &Device::Cpu).pp("x"),
        &bad,
        256,
        0.1
    )
    .is_err());
}

#[test]
fn max_pool_takes_each_groups_maximum_and_routes_the_gradient_there() {
    use baselines::pointnet::max_pool;
    use candle_core::{Tensor, Var};
    let (m, k, c) = (5, 4, 3);
    let mut r = common::rng(3);
    let values: Vec<f64> = (0..m * k * c)
        .map(|_| rand::Rng::random_range(&mut r, -1.0..1.0))
        .collect();
    let h = Var::from_tensor(&Tensor::from_vec(values.clone(), (m * k, c), &Device::Cpu).unwrap())
        .unwrap();
    let out = max_pool(h.as_tensor(), m, k).unwrap();
    let got = out.to_vec2::<f64>().unwrap();
    // d/dh of sum(w * out) with distinct weights per output entry
    let w: Vec<f64> = (0..m * c).map(|i| 1.0 + i as f64).collect();
    let wt = Tensor::from_vec(w.clone(), (m, c), &Device::Cpu).unwrap();
    let grad = (out * wt)
        .unwrap()
        .sum_all()
        .unwrap()
        .backward()
        .unwrap()
        .get(h.as_tensor())
        .unwrap()
        .to_vec2::<f64>()
        .unwrap();
    for centre in 0..m {
        for ch in 0..c {
            let col: Vec<f64> = (0..k).map(|j| values[(centre * k + j) * c + ch]).collect();
            let (best, max) = col
                .iter()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |b, (j, &v)| if v > b.1 { (j, v) } else { b },
                );
            assert_eq!(got[centre][ch], max);
            for j in 0..k {
                let want = if j == best { w[centre * c + ch] } else { 0.0 };
                assert_eq!(
                    grad[centre * k + j][ch],
                    want,
                    "centre {centre} row {j} ch {ch}"
                );
            }
        }
    }
    assert!(max_pool(h.as_tensor(), m, k + 1).is_err());
}
