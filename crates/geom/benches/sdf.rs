//! SDF grid queries per second, exact (BVH) queries, and the grid build time of the largest MultiDex
//! mesh (contactdb+piggy_bank, 82k triangles) when ../shared is present.

use criterion::{criterion_group, criterion_main, Criterion};
use geom::{primitives, sample_surface, MeshQuery, SdfOptions, SignedDistanceField};

fn sdf(c: &mut Criterion) {
    let mesh = match geom::shared_data_dir() {
        Some(d) => {
            geom::load_mesh(d.join("multidex/objects/contactdb/piggy_bank/piggy_bank.stl")).unwrap()
        }
        None => {
            println!("../shared not found: benchmarking a sphere mesh instead of piggy_bank");
            primitives::sphere_mesh(0.08, 256).unwrap()
        }
    };
    println!("mesh {}: {} triangles", mesh.name(), mesh.triangles().len());
    let options = SdfOptions::default();
    let mut group = c.benchmark_group("sdf_build");
    group.sample_size(10);
    group.bench_function("build_64_largest_mesh", |b| {
        b.iter(|| SignedDistanceField::build(&mesh, &options).unwrap())
    });
    group.finish();
    let grid = SignedDistanceField::build(&mesh, &options).unwrap();
    let query = MeshQuery::new(&mesh);
    let pts: Vec<[f32; 3]> = sample_surface(&mesh, 100_000, 1)
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            [
                p[0] as f32 + 0.003 * ((i % 7) as f32 - 3.0),
                p[1] as f32,
                p[2] as f32,
            ]
        })
        .collect();
    c.bench_function("grid_query_100k", |b| b.iter(|| grid.sample_batch(&pts)));
    let p64: Vec<[f64; 3]> = pts[..1000]
        .iter()
        .map(|&p| geom::vec3::from_f32(p))
        .collect();
    c.bench_function("exact_signed_distance_1k", |b| {
        b.iter(|| {
            p64.iter()
                .map(|&p| query.signed_distance(p).distance)
                .sum::<f64>()
        })
    });
    let cloud = sample_surface(&mesh, 30_000, 2).points_f32();
    c.bench_function("fps_30k_to_2048", |b| {
        b.iter(|| geom::fps(&cloud, 2048, 0).unwrap())
    });
}

criterion_group!(benches, sdf);
criterion_main!(benches);
