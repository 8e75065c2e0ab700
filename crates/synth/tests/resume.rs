//! A job interrupted between chunks and resumed writes exactly the chunks of an uninterrupted run,
//! whatever the thread count; a chunk of another configuration is refused.

use std::path::Path;

use geom::shared_data_dir;
use synth::job::ChunkRecord;
use synth::pipeline::load_synth_hand;
use synth::{JobConfig, ObjectTask, Optimizer, SynthError, SynthJob};

fn grasps_of(dir: &Path, n: usize) -> Vec<String> {
    (0..n)
        .map(|c| {
            let p = dir.join(format!("chunks/contactdb+cube_small/chunk_{c:05}.json"));
            let mut r: ChunkRecord =
                serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
            r.cpu_seconds = 0.0;
            r.wall_seconds = 0.0;
            serde_json::to_string(&r.attempts).unwrap()
        })
        .collect()
}

#[test]
fn resume_after_interruption_equals_uninterrupted_run() {
    let Some(data) = shared_data_dir() else {
        println!("skipped: no shared data");
        return;
    };
    let hand = load_synth_hand(None).unwrap();
    let mut config = JobConfig::new(5, Optimizer::parse("anneal", 20).unwrap());
    config.chunk_size = 3;
    config.sdf_resolution = 24;
    config.max_attempts_per_grasp = 3;
    let task = ObjectTask {
        name: "contactdb+cube_small".into(),
        split: "train".into(),
        mesh: data.join("multidex/objects/contactdb/cube_small/cube_small.stl"),
        target: 2,
    };
    let root = std::env::temp_dir().join(format!("synth_resume_{}", std::process::id()));
    let cache = root.join("cache");
    let (full, cut) = (root.join("full"), root.join("cut"));
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let a = SynthJob::new(config.clone(), hand.clone(), &full, &cache).unwrap();
    let pa = pool(2)
        .install(|| a.run_object(&task, true, |_| {}))
        .unwrap();
    assert!(pa.complete && pa.chunks >= 2);
    let b = SynthJob::new(config.clone(), hand.clone(), &cut, &cache).unwrap();
    pool(1)
        .install(|| b.run_object(&task, true, |_| {}))
        .unwrap();
    let dir = cut.join("chunks/contactdb+cube_small");
    for c in 1..pa.chunks {
        std::fs::remove_file(dir.join(format!("chunk_{c:05}.json"))).unwrap();
    }
    std::fs::write(dir.join(".chunk_00001.json.partial"), b"{\"trunc").unwrap();
    let pb = pool(1)
        .install(|| b.run_object(&task, true, |_| {}))
        .unwrap();
    assert_eq!(pb.chunks, pa.chunks);
    assert_eq!(pb.attempts, pa.attempts);
    assert_eq!(grasps_of(&full, pa.chunks), grasps_of(&cut, pb.chunks));
    assert!(!cut
        .join(format!(
            "chunks/contactdb+cube_small/chunk_{:05}.json",
            pa.chunks
        ))
        .exists());

    let other = JobConfig::new(6, config.optimizer);
    let c = SynthJob::new(
        JobConfig {
            chunk_size: 3,
            ..other
        },
        hand,
        &full,
        &cache,
    )
    .unwrap();
    assert!(matches!(
        c.read_chunk(&task.name, 0, &c.object_fingerprint(&task).unwrap()),
        Err(SynthError::Chunk { .. })
    ));
    std::fs::remove_dir_all(&root).ok();
}

/// The heavy-object energy is resolved per object before fingerprinting: an object below the mass
/// keeps the fingerprint of a configuration without the option (so the chunks of a run made
/// without it stay valid), one above gets the wrap term and a fingerprint of its own.
#[test]
fn heavy_objects_get_their_own_energy_and_fingerprint() {
    let config = JobConfig::new(0, Optimizer::parse("anneal", 1600).unwrap());
    let heavy = config
        .heavy
        .expect("the default treats heavy objects apart");
    let without = JobConfig {
        heavy: None,
        ..config.clone()
    };
    let light = config.for_mass(0.5 * heavy.from_mass_kg);
    assert_eq!(light, without);
    assert_eq!(light.fingerprint(), without.fingerprint());
    let big = config.for_mass(heavy.from_mass_kg);
    assert_eq!(big.weights.wrap, heavy.wrap);
    assert_ne!(big.fingerprint(), without.fingerprint());
}
