//! L_phys and its gradient for 64 GenDexGrasp apple grasps (M = 6, default T_sim) on 2 threads: the
//! paper's loss (guidance) and the refinement loss with the penetration term.

use criterion::{criterion_group, criterion_main, Criterion};
use diffphys::{FieldOptions, ObjectField, PhysConfig, PhysLoss};
use hand::{Grasp, HandModel};

fn bench(c: &mut Criterion) {
    let Some(data) = geom::shared_data_dir() else {
        println!("skipped phys_loss bench: ../shared/data not found");
        return;
    };
    let mesh = geom::load_mesh(data.join("multidex/objects/contactdb/apple/apple.stl"))
        .expect("apple mesh");
    let field = ObjectField::from_mesh(&mesh, &FieldOptions::default()).expect("field");
    let hand = HandModel::shadowhand().expect("hand");
    let csv =
        std::fs::read_to_string(data.join("reference/gendexgrasp_apple_grasps/apple_final_q.csv"))
            .expect("grasps");
    let grasps: Vec<Grasp> = csv
        .lines()
        .skip(1)
        .take(64)
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .skip(3)
                .map(|x| x.parse().expect("number"))
                .collect();
            Grasp::from_slice(&v, 24).expect("grasp")
        })
        .collect();
    let loss = PhysLoss::new(&field, &hand, PhysConfig::default()).expect("loss");
    let refinement = PhysLoss::new(&field, &hand, PhysConfig::refinement()).expect("loss");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool");
    let mut g = c.benchmark_group("phys_loss_64_grasps_2_threads");
    g.sample_size(30);
    g.bench_function("loss_and_grad", |b| {
        b.iter(|| pool.install(|| loss.loss_and_grad(&grasps)))
    });
    g.bench_function("loss_and_grad_refinement", |b| {
        b.iter(|| pool.install(|| refinement.loss_and_grad(&grasps)))
    });
    g.bench_function("loss_only", |b| {
        b.iter(|| pool.install(|| loss.loss(&grasps)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
