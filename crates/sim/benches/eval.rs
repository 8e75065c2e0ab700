//! Throughput of the whole test on the first 64 GenDexGrasp apple grasps under both variants
//! (`cargo bench -p sim --bench eval`; needs ../shared/data, skipped without it). Criterion's
//! throughput line is in grasps per second on rayon's thread pool (`RAYON_NUM_THREADS`). The
//! evaluator stops a grasp's test at its first failed direction (`sim::trial::Pushes`), so the figure
//! depends on how many grasps fail; `examples/phases.rs` splits one grasp's time into its phases.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sim::job::{load_hand, multidex_mesh_path};
use sim::object::{DecompositionCache, ObjectModel};
use sim::protocol::Protocol;
use sim::Evaluator;

/// Grasps per iteration.
const GRASPS: usize = 64;

fn apple_grasps(data: &std::path::Path) -> Vec<Vec<f64>> {
    let path = data.join("reference/gendexgrasp_apple_grasps/apple_final_q.npy");
    let hand::io::NpyArray::Numeric { shape, data: flat } =
        hand::io::read_npy(path).expect("apple grasps")
    else {
        panic!("apple grasps are not numeric");
    };
    flat.chunks(shape[shape.len() - 1])
        .take(GRASPS)
        .map(<[f64]>::to_vec)
        .collect()
}

fn eval(c: &mut Criterion) {
    let Some(data) = geom::shared_data_dir() else {
        eprintln!("skipped: ../shared/data not found");
        return;
    };
    let hand = load_hand(None).expect("hand");
    let apple = ObjectModel::load(
        "contactdb+apple",
        &multidex_mesh_path(&data.join("multidex/objects"), "contactdb+apple"),
        &DecompositionCache::in_memory(),
    )
    .expect("apple mesh");
    let grasps = apple_grasps(&data);
    let mut group = c.benchmark_group("apple64");
    group.sample_size(10);
    group.throughput(Throughput::Elements(grasps.len() as u64));
    for protocol in [Protocol::Isaac, Protocol::Strict] {
        let ev =
            Evaluator::new(protocol, sim::protocol::PUSH_STEPS, hand.clone()).expect("evaluator");
        group.bench_function(protocol.name(), |b| {
            b.iter(|| ev.evaluate(&apple, &grasps, 0))
        });
    }
    group.finish();
}

criterion_group!(benches, eval);
criterion_main!(benches);
