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
