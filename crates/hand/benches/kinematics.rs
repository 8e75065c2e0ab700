//! Forward kinematics + 1,600 surface points for 1,024 grasps, and the surface VJP for the same batch.

use criterion::{criterion_group, criterion_main, Criterion};
use hand::HandModel;

fn batch(hand: &HandModel, n: usize) -> Vec<f32> {
    let mid = hand.limits().midpoint();
    (0..n)
        .flat_map(|i| {
            let s = i as f64 * 0.001;
            let mut g = vec![s, -s, 0.1, 1.0, s, 0.0, 0.0, 1.0, -s];
            g.extend(mid.iter().map(|q| q + s));
            g.into_iter().map(|v| v as f32)
        })
        .collect()
}

fn kinematics(c: &mut Criterion) {
    let hand = HandModel::shadowhand().unwrap();
    let grasps = batch(&hand, 1024);
    let p = hand.surface().points.len();
    c.bench_function("fk_surface_1024x1600_f32", |b| {
        b.iter(|| hand.surface_points_batch(&grasps).unwrap())
    });
    let grad = vec![[0.1f32, -0.2, 0.3]; 1024 * p];
    c.bench_function("surface_vjp_1024x1600_f32", |b| {
        b.iter(|| hand.surface_vjp_batch(&grasps, &grad).unwrap())
    });
    let g64: Vec<f64> = grasps[..33].iter().map(|&v| v as f64).collect();
    c.bench_function("jacobian_1600_points_single", |b| {
        b.iter(|| {
            hand.points_with_jacobian(&g64, &hand.surface().points)
                .unwrap()
        })
    });
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
