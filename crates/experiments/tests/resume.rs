//! An experiment's work outlasts it. One interrupted while it trains a model resumes it: a GAGrasp
//! data-efficiency model, or a baseline, stopped after 2 of 4 updates and finished by the store
//! has the weights of an uninterrupted run, bit for bit. And a report is rebuilt from the score
//! ledger alone once the models it trained are gone. Needs the dataset in `data/synth` and the
//! meshes in `../shared`; skips without them.

use experiments::models::{ModelKind, ModelStore};
use model::progress::Silent;
use model::ModelSize;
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

fn weights(store: &ModelStore, kind: ModelKind, fraction: f64) -> Vec<u8> {
    let dir = store.location(kind, fraction);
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
        .generator(ModelKind::Gagrasp, fraction, &hand, &mut Silent)
        .unwrap();

    // the first two updates, then a "kill": a checkpoint short of its last update
    halves.claim(ModelKind::Gagrasp, fraction).unwrap();
    let mut t = model::pipeline::trainer(&halves.gagrasp_train_job(fraction)).unwrap();
    t.train_step().unwrap();
    t.train_step().unwrap();
    t.save(&halves.location(ModelKind::Gagrasp, fraction))
        .unwrap();
    assert!(halves.is_unfinished(ModelKind::Gagrasp, fraction));
    assert!(!whole.is_unfinished(ModelKind::Gagrasp, fraction));

    halves
        .generator(ModelKind::Gagrasp, fraction, &hand, &mut Silent)
        .unwrap();
    assert!(!halves.is_unfinished(ModelKind::Gagrasp, fraction));
    let kind = ModelKind::Gagrasp;
    assert!(weights(&whole, kind, fraction) == weights(&halves, kind, fraction));
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn an_interrupted_baseline_resumes_to_the_uninterrupted_weights() {
    let (a, b) = (tmp("baseline-whole"), tmp("baseline-halves"));
    let (Some(whole), Some(halves)) = (store(&a), store(&b)) else {
        eprintln!("skipped: data/synth or ../shared not found");
        return;
    };
    let hand = Arc::new(hand::HandModel::shadowhand().unwrap());
    let (fraction, preset) = (0.05, baselines::Preset::FfhnetTiny);
    let kind = ModelKind::Baseline(preset);
    whole.generator(kind, fraction, &hand, &mut Silent).unwrap();
    assert!(!whole.is_unfinished(kind, fraction));

    halves.claim(kind, fraction).unwrap();
    let mut t = halves.baseline_trainer(preset, fraction, &hand).unwrap();
    t.train_step().unwrap();
    t.train_step().unwrap();
    t.save(&halves.location(kind, fraction)).unwrap();
    assert!(halves.is_unfinished(kind, fraction));

    halves
        .generator(kind, fraction, &hand, &mut Silent)
        .unwrap();
    assert!(!halves.is_unfinished(kind, fraction));
    assert!(weights(&whole, kind, fraction) == weights(&halves, kind, fraction));
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn a_report_is_rebuilt_from_the_score_ledger_once_its_models_are_gone() {
    let runs = tmp("ledger");
    let Some(store) = store(&runs) else {
        eprintln!("skipped: data/synth or ../shared not found");
        return;
    };
    let objects =
        experiments::run::load_objects(&store.data, &store.meshes, "test", Some(1), &runs).unwrap();
    let kind = ModelKind::Baseline(baselines::Preset::FfhnetTiny);
    let out = runs.join("report");
    let mut setup = experiments::Setup {
        models: vec![kind],
        objects,
        scoring: experiments::Scoring::new(model::SamplerOptions {
            n: 2,
            ..model::SamplerOptions::default()
        }),
        fractions: vec![0.05],
        lambdas: vec![],
        scales: vec![1.0],
        ledger: experiments::ledger::Ledger {
            dir: runs.join("ledger"),
        },
        no_train: false,
        lambda: 1.0,
        refine_iters: 0,
        polish_steps: 0,
        polish_oversample: 1,
        out: out.clone(),
        command: "test".into(),
        hand: Arc::new(hand::HandModel::shadowhand().unwrap()),
        hooks: experiments::Hooks::quiet(),
        store,
    };
    let report = experiments::Experiment::DataEfficiency;
    experiments::run(report, &setup).unwrap();
    let first = std::fs::read(out.join("data-efficiency.json")).unwrap();
    let model_dir = setup.store.location(kind, 0.05);
    assert!(model_dir.is_dir(), "the experiment trained its model");

    std::fs::remove_dir_all(&model_dir).unwrap();
    std::fs::remove_file(out.join("data-efficiency.json")).unwrap();
    experiments::run(report, &setup).unwrap();
    assert!(!model_dir.exists(), "the model was trained again");
    let second = std::fs::read(out.join("data-efficiency.json")).unwrap();
    assert!(first == second, "the rebuilt report's scores differ");

    // without training, a fraction never trained is listed as pending, the rest as before
    setup.no_train = true;
    setup.fractions = vec![0.05, 0.1];
    experiments::run(report, &setup).unwrap();
    assert!(
        !setup.store.location(kind, 0.1).exists(),
        "--no-train trained"
    );
    let third = std::fs::read(out.join("data-efficiency.json")).unwrap();
    assert!(first == third, "the pending fraction changed the scores");
    let md = std::fs::read_to_string(out.join("data-efficiency.md")).unwrap();
    assert!(md.contains("Pending") && md.contains("@ 10%"), "{md}");
    // an experiment that cannot list a score as pending stops with an error naming the model
    let err = experiments::run(experiments::Experiment::OodPoses, &setup).unwrap_err();
    assert!(
        matches!(err, experiments::ExperimentError::Untrained(_)),
        "{err}"
    );
    assert!(err.to_string().contains("ffhnet"), "{err}");
    let _ = std::fs::remove_dir_all(&runs);
}
