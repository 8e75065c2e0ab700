//! An experiment interrupted while it trains a model resumes it: a GAGrasp data-efficiency model
//! stopped after 2 of 4 updates and finished by the store has the weights of an uninterrupted
//! run, bit for bit. Needs the dataset in `data/synth` and the meshes in `../shared`; skips
//! without them.

use experiments::models::{ModelKind, ModelStore};
use model::cli::ModelSize;
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn store(runs: &Path) -> Option<ModelStore> {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/synth");
    let meshes = geom::shared_data_dir()?.join("multidex/objects");
    if !data.is_dir() || !meshes.is_dir() {
        return None;
    }
    Some(ModelStore {
        data,
        meshes,
        runs: runs.to_path_buf(),
        gagrasp_checkpoint: runs.join("no-main-checkpoint"),
        seed: 3,
        steps: 4,
        gagrasp_size: ModelSize::Tiny,
    })
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gagrasp-resume-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn weights(store: &ModelStore, fraction: f64) -> Vec<u8> {
    let dir = store.location(ModelKind::Gagrasp, fraction);
    std::fs::read(dir.join("checkpoint/model.safetensors")).expect("weights")
}

#[test]
fn an_interrupted_experiment_model_resumes_to_the_uninterrupted_weights() {
    let (a, b) = (tmp("whole"), tmp("halves"));
    let (Some(whole), Some(halves)) = (store(&a), store(&b)) else {
        eprintln!("skipped: data/synth or ../shared not found");
        return;
    };
    let hand = Arc::new(hand::HandModel::shadowhand().unwrap());
    let fraction = 0.05;
    whole
        .generator(ModelKind::Gagrasp, fraction, &hand)
        .unwrap();

    // the first two updates, then a "kill": a checkpoint short of its last update
    let mut t = model::cli::trainer(&halves.gagrasp_train_args(fraction)).unwrap();
    t.train_step().unwrap();
    t.train_step().unwrap();
    t.save(&halves.location(ModelKind::Gagrasp, fraction))
        .unwrap();
    assert!(halves.is_unfinished(ModelKind::Gagrasp, fraction));
    assert!(!whole.is_unfinished(ModelKind::Gagrasp, fraction));

    halves
        .generator(ModelKind::Gagrasp, fraction, &hand)
        .unwrap();
    assert!(!halves.is_unfinished(ModelKind::Gagrasp, fraction));
    assert!(weights(&whole, fraction) == weights(&halves, fraction));
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}
