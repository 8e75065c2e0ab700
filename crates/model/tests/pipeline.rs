//! `run_train` / `run_sample` on a data directory written here (a box mesh and its grasp file),
//! and the typed errors for bad data directories.

mod common;

use common::{grasp, hand, rng, rotation};
use model::pipeline::{run_sample, run_train, SampleJob, TrainJob};
use model::progress::Silent;
use model::{ModelError, ModelSize, SamplerOptions};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("model-pipeline-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn args(data: &Path, out: &Path, steps: usize, resume: bool) -> TrainJob {
    TrainJob {
        seed: 2,
        resume,
        max_grasps: Some(5),
        steps,
        size: ModelSize::Tiny,
        objects_per_batch: 1,
        grasps_per_object: 4,
        lr: 1e-3,
        checkpoint_every: 0,
        ..TrainJob::new(data, out)
    }
}

fn write_box_data(dir: &Path) {
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    let mesh = geom::primitives::box_mesh([0.03, 0.04, 0.05]).unwrap();
    geom::write_binary_stl(dir.join("meshes/box.stl"), &mesh).unwrap();
    let mut r = rng(4);
    let grasps: Vec<Vec<f64>> = (0..6)
        .map(|_| {
            let mut g = grasp(&mut r, [0.0; 3]);
            g[3..9].copy_from_slice(&hand::matrix_to_rot6d(&rotation(&mut r)));
            g
        })
        .collect();
    let n = grasps.len();
    let set = hand::GraspSet::from_rows(24, &grasps).unwrap();
    hand::io::GraspFile::new(&hand(), &set, vec!["box".into(); n])
        .write(dir.join("box.json"))
        .unwrap();
}

#[test]
fn train_resume_and_sample_through_the_pipeline() {
    let data = tmp("data");
    write_box_data(&data);
    let out = tmp("out");
    let first = run_train(&args(&data, &out, 2, false), &mut Silent).unwrap();
    assert_eq!((first.grasps, first.objects), (5, 1));
    assert_eq!(first.summary.last_step, 2);
    // a second fresh run into the same directory is refused
    let err = run_train(&args(&data, &out, 2, false), &mut Silent).unwrap_err();
    assert!(err.to_string().contains("--resume"), "{err}");
    // a resume with another seed is refused; with the same seed it continues
    let mut other = args(&data, &out, 3, true);
    other.seed = 3;
    assert!(run_train(&other, &mut Silent).is_err());
    // a resume that changes the run's settings, or asks for fewer updates than done, is refused
    // (they used to be ignored silently, and --steps rewrote the checkpoint's config)
    let resumed = TrainJob::resuming(&data, &out).unwrap();
    assert_eq!(
        resumed,
        TrainJob {
            resume: true,
            max_grasps: None,
            ..args(&data, &out, 2, true)
        }
    );
    for (flag, changed) in [
        (
            "--lr",
            TrainJob {
                lr: 5e-4,
                ..resumed.clone()
            },
        ),
        (
            "--size",
            TrainJob {
                size: ModelSize::Small,
                ..resumed.clone()
            },
        ),
        (
            "--objects-per-batch",
            TrainJob {
                objects_per_batch: 2,
                ..resumed.clone()
            },
        ),
        (
            "--keypoints",
            TrainJob {
                keypoints: true,
                ..resumed.clone()
            },
        ),
        (
            "--steps",
            TrainJob {
                steps: 1,
                ..resumed.clone()
            },
        ),
        (
            "--clean-loss",
            TrainJob {
                clean_loss: Some(0.01),
                ..resumed.clone()
            },
        ),
    ] {
        let err = run_train(&changed, &mut Silent).unwrap_err();
        assert!(err.to_string().contains(flag), "{flag}: {err}");
    }
    let more = run_train(&args(&data, &out, 3, true), &mut Silent).unwrap();
    assert_eq!((more.summary.first_step, more.summary.last_step), (2, 3));

    // the checkpoint records the training object's size, and sampling warns outside it
    let box_mesh = geom::load_mesh(data.join("meshes/box.stl")).unwrap();
    let diagonal = geom::vec3::norm(box_mesh.bounds().extent());
    let [lo, hi] = model::Checkpoint::open(&out)
        .unwrap()
        .meta
        .object_diagonals_m
        .unwrap();
    assert_eq!(lo, hi);
    assert!(lo <= diagonal && lo > 0.97 * diagonal, "{lo} vs {diagonal}");

    let samples = tmp("samples");
    let sample_args = |scale: f64| SampleJob {
        checkpoint: out.clone(),
        object: Some(data.join("meshes/box.stl")),
        cloud: None,
        scale,
        options: SamplerOptions {
            batch: 2,
            ..SamplerOptions::ancestral(3, 0)
        },
        polish: Some(synth::PolishConfig {
            steps: 10,
            ..synth::PolishConfig::default()
        }),
        out: samples.clone(),
    };
    for (scale, warning) in [(0.5, Some("smaller")), (1.6, Some("larger")), (1.0, None)] {
        let warnings = run_sample(&sample_args(scale), &Silent).unwrap().warnings;
        match warning {
            Some(w) => assert!(
                warnings.len() == 1 && warnings[0].contains(w),
                "{warnings:?}"
            ),
            None => assert!(warnings.is_empty(), "{warnings:?}"),
        }
    }
    let mut bad = sample_args(1.0);
    bad.options.guidance_penetration = -1.0;
    let err = run_sample(&bad, &Silent).unwrap_err();
    assert!(err.to_string().contains("--guidance-penetration"), "{err}");
    let s = run_sample(&sample_args(1.0), &Silent).unwrap();
    let file = hand::io::GraspFile::read(&s.json).unwrap();
    assert_eq!(file.grasps.len(), 3);
    assert_eq!(file.objects, vec!["box"; 3]);
    assert!(s.pt.is_file());

    // oversampling draws 3 x 3 grasps and keeps 3 of them: the polished draws of lowest energy
    let mut nine = sample_args(1.0);
    nine.options.n = 9;
    nine.out = samples.join("nine");
    let drawn = hand::io::GraspFile::read(&run_sample(&nine, &Silent).unwrap().json).unwrap();
    let mut best = sample_args(1.0);
    best.polish = best
        .polish
        .map(|p| synth::PolishConfig { oversample: 3, ..p });
    best.out = samples.join("best");
    let kept = hand::io::GraspFile::read(&run_sample(&best, &Silent).unwrap().json).unwrap();
    assert_eq!(kept.grasps.len(), 3);
    let positions: Vec<Option<usize>> = kept
        .grasps
        .iter()
        .map(|g| drawn.grasps.iter().position(|d| d == g))
        .collect();
    assert!(
        positions.iter().all(Option::is_some) && positions.windows(2).all(|w| w[0] < w[1]),
        "kept grasps are draws, in order: {positions:?}"
    );

    // an output that cannot be written is refused before sampling, creating nothing
    let blocker = tmp("blocker");
    std::fs::write(&blocker, b"a file").unwrap();
    let mut into_file = sample_args(1.0);
    into_file.out = blocker.join("samples");
    let err = run_sample(&into_file, &Silent).unwrap_err();
    assert!(err.to_string().contains("is not a directory"), "{err}");
    assert!(!blocker.join("samples").exists());
    // grasps.json and grasps.pt are written both or neither
    let half = tmp("half");
    std::fs::create_dir_all(half.join("grasps.pt")).unwrap();
    let mut blocked = sample_args(1.0);
    blocked.out = half.clone();
    assert!(run_sample(&blocked, &Silent).is_err());
    assert!(
        !half.join("grasps.json").exists(),
        "grasps.json left behind"
    );
    let leftovers: Vec<_> = std::fs::read_dir(&half)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .filter(|n| n != "grasps.pt")
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    for d in [blocker, half] {
        let _ = std::fs::remove_dir_all(&d);
        let _ = std::fs::remove_file(&d);
    }
    for d in [data, out, samples] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn bad_data_directories_are_typed_errors() {
    let out = tmp("bad-out");
    let missing = tmp("missing");
    let err = run_train(&args(&missing, &out, 1, false), &mut Silent).unwrap_err();
    assert!(matches!(err, ModelError::Data { .. }), "{err}");

    let empty = tmp("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let err = run_train(&args(&empty, &out, 1, false), &mut Silent).unwrap_err();
    assert!(err.to_string().contains("no grasp JSON"), "{err}");

    let no_mesh = tmp("nomesh");
    write_box_data(&no_mesh);
    std::fs::remove_file(no_mesh.join("meshes/box.stl")).unwrap();
    let err = run_train(&args(&no_mesh, &out, 1, false), &mut Silent).unwrap_err();
    assert!(
        err.to_string().contains("no mesh for object \"box\""),
        "{err}"
    );

    let corrupt = tmp("corrupt");
    write_box_data(&corrupt);
    std::fs::write(corrupt.join("box.json"), "{\"layout\": 1").unwrap();
    let err = run_train(&args(&corrupt, &out, 1, false), &mut Silent).unwrap_err();
    assert!(matches!(err, ModelError::Hand(_)), "{err}");
    for d in [out, empty, no_mesh, corrupt] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// A run with the clean-grasp loss finds its object's mesh, records the loss in its checkpoint
/// and reports it, new and resumed.
#[test]
fn a_run_with_the_clean_grasp_loss_trains_and_resumes() {
    let data = tmp("clean-data");
    write_box_data(&data);
    let out = tmp("clean-out");
    let job = |steps: usize, resume: bool| TrainJob {
        clean_loss: Some(0.01),
        ..args(&data, &out, steps, resume)
    };
    let first = run_train(&job(2, false), &mut Silent).unwrap();
    assert_eq!(first.summary.last_step, 2);
    let ckpt = model::Checkpoint::open(&out).unwrap();
    assert_eq!(ckpt.meta.train.clean_loss.map(|c| c.weight), Some(0.01));
    assert_eq!(
        TrainJob::resuming(&data, &out).unwrap().clean_loss,
        Some(0.01)
    );
    let more = run_train(&job(3, true), &mut Silent).unwrap();
    assert_eq!((more.summary.first_step, more.summary.last_step), (2, 3));
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    assert!(csv.lines().skip(1).all(|l| !l.ends_with(",,")), "{csv}");
    // without the meshes the run is refused before it trains
    let bare = tmp("clean-bare");
    std::fs::create_dir_all(&bare).unwrap();
    for f in std::fs::read_dir(&data).unwrap().flatten() {
        if f.path().is_file() {
            std::fs::copy(f.path(), bare.join(f.file_name())).unwrap();
        }
    }
    let elsewhere = tmp("clean-elsewhere");
    let err = run_train(
        &TrainJob {
            clean_loss: Some(0.01),
            meshes: Some(bare.join("no-meshes")),
            ..args(&bare, &elsewhere, 2, false)
        },
        &mut Silent,
    )
    .unwrap_err();
    assert!(err.to_string().contains("no-meshes"), "{err}");
    for d in [data, out, bare, elsewhere] {
        let _ = std::fs::remove_dir_all(d);
    }
}
