//! Render time of a grasp picture (1024×768, 2× supersampled, full-resolution hand and a 20k-triangle
//! object) and build time of a viewer page of 64 grasps.

use criterion::{criterion_group, criterion_main, Criterion};
use hand::HandModel;
use viz::{render_grasp_with, viewer_html, HandMeshes, RenderOptions, View, ViewerGrasp};

fn grasps(hand: &HandModel, n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| {
            let a = i as f64 * 0.7;
            let mut g = vec![0.12 * a.cos(), 0.12 * a.sin(), 0.02];
            g.extend(hand::matrix_to_rot6d(&hand::pose::axis_angle(
                [0.0, 0.0, 1.0],
                a,
            )));
            g.extend(hand.limits().midpoint());
            g
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let hand = HandModel::shadowhand().expect("hand");
    let object = geom::primitives::sphere_mesh(0.04, 140).expect("sphere");
    let meshes = HandMeshes::new(&hand, None).expect("meshes");
    let g = grasps(&hand, 64);
    let options = RenderOptions::default();
    c.bench_function("render_grasp 1024x768 ss2", |b| {
        b.iter(|| render_grasp_with(&object, &hand, &meshes, &g[0], View::Auto, &options))
    });
    let set = hand::GraspSet::from_rows(hand.dof(), &g).expect("grasp rows");
    let viewer = ViewerGrasp::numbered(&set);
    c.bench_function("viewer page 64 grasps", |b| {
        b.iter(|| viewer_html("bench", &object, &hand, &viewer))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
