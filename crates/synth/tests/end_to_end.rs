//! The synthesiser end to end on a small case: two MultiDex objects, two accepted grasps each, from
//! the job to the dataset files. The MultiDex `.pt` and the project's JSON hold the same grasps in the
//! same order, the manifest counts them, and every stored grasp passes the `isaac` test and the
//! `strict` test clean again when the evaluator re-runs it from the file.

use geom::shared_data_dir;
use hand::io::{GraspFile, MultiDexFile};
use sim::{DecompositionCache, Evaluator, ObjectModel, Protocol};
use synth::dataset::write_dataset;
use synth::pipeline::load_synth_hand;
use synth::{JobConfig, ObjectTask, Optimizer, SynthJob};

#[test]
fn two_objects_from_job_to_dataset_files() {
    let Some(data) = shared_data_dir() else {
        println!("skipped: no shared data");
        return;
    };
    let hand = load_synth_hand(None).unwrap();
    let mut config = JobConfig::new(3, Optimizer::parse("anneal", 400).unwrap());
    config.chunk_size = 4;
    config.sdf_resolution = 24;
    config.max_attempts_per_grasp = 12;
    let root = std::env::temp_dir().join(format!("synth_e2e_{}", std::process::id()));
    let out = root.join("out");
    let cache = root.join("cache");
    let job = SynthJob::new(config, hand, &out, &cache).unwrap();
    // two objects the hand holds often (a quarter of the attempts on the apple pass `strict`)
    let tasks: Vec<ObjectTask> = [("contactdb", "apple"), ("ycb", "rubiks_cube")]
        .iter()
        .map(|(set, name)| ObjectTask {
            name: format!("{set}+{name}"),
            split: "train".into(),
            mesh: data.join(format!("multidex/objects/{set}/{name}/{name}.stl")),
            target: 2,
        })
        .collect();
    let progress: Vec<_> = tasks
        .iter()
        .map(|t| job.run_object(t, true, |_| {}).unwrap())
        .collect();
    for p in &progress {
        println!(
            "FUNNEL {}: {} attempts, {} prefiltered, {} strict, {} clean, {} isaac, {} accepted",
            p.task.name,
            p.attempts,
            p.prefiltered,
            p.strict_passed,
            p.strict_clean,
            p.isaac_passed,
            p.accepted
        );
    }
    for p in &progress {
        assert!(p.complete, "{}: {} attempts", p.task.name, p.attempts);
        assert_eq!(p.kept.len(), 2, "{}", p.task.name);
    }
    let (manifest, files) = write_dataset(
        job.hand_model(),
        &job.config,
        &progress,
        Vec::new(),
        "test",
        &out,
    )
    .unwrap();
    assert_eq!(files.len(), 3);
    assert_eq!(manifest.totals.grasps, 4);
    assert_eq!(manifest.grasps.len(), 4);

    let json = GraspFile::read(out.join("grasps.json")).unwrap();
    let pt = MultiDexFile::read(out.join("shadowhand.pt"), 33).unwrap();
    assert_eq!(json.grasps.len(), 4);
    assert_eq!(pt.items.len(), 4);
    for ((g, o), item) in json.grasps.iter().zip(&json.objects).zip(&pt.items) {
        assert_eq!(o, &item.object);
        for (a, b) in g.iter().zip(&item.q) {
            assert!((a - b).abs() < 1e-5, "{o}: JSON {a} vs .pt {b}");
        }
    }

    let isaac = Evaluator::new(
        Protocol::Isaac,
        sim::protocol::PUSH_STEPS,
        job.hand_model().clone(),
    )
    .unwrap();
    let strict = Evaluator::new(
        Protocol::Strict,
        sim::protocol::PUSH_STEPS,
        job.hand_model().clone(),
    )
    .unwrap();
    let decompositions = DecompositionCache::in_memory();
    for task in &tasks {
        let object = ObjectModel::new(
            task.name.clone(),
            geom::load_mesh(&task.mesh).unwrap(),
            &decompositions,
        )
        .unwrap();
        let (grasps, records): (Vec<Vec<f64>>, Vec<_>) = json
            .grasps
            .iter()
            .zip(&json.objects)
            .zip(&manifest.grasps)
            .filter(|((_, o), _)| **o == task.name)
            .map(|((g, _), r)| (g.clone(), r))
            .unzip();
        assert_eq!(grasps.len(), 2);
        for (i, (g, r)) in grasps.iter().zip(&records).enumerate() {
            let again = isaac.evaluate_one(&object, i, g);
            assert!(
                again.success,
                "{} grasp {i} fails isaac on re-evaluation",
                task.name
            );
            let again = strict.evaluate_one(&object, i, g);
            assert!(r.strict_success && r.strict_clean, "{}: {r:?}", task.name);
            assert!(
                again.success && again.clean,
                "{} grasp {i} fails strict on re-evaluation",
                task.name
            );
            assert!(r.margin_worst_displacement_m.is_some_and(|d| d < 0.02));
        }
    }
    std::fs::remove_dir_all(&root).ok();
}
