//! Training: both baselines overfit a tiny dataset, and runs are deterministic by seed, whatever
//! the thread count (the batch's objects are back-propagated side by side).

mod common;

use baselines::{
    BaselineConfig, BaselineTrainer, FfhnetConfig, GraspGenerator, SceneDiffuserConfig,
};
use model::TrainConfig;

fn config(seed: u64, steps: usize, lr: f64) -> TrainConfig {
    let mut c = TrainConfig::new(seed, steps);
    c.objects_per_batch = 1;
    c.grasps_per_object = 16;
    c.lr.peak = lr;
    c.checkpoint_every = 0;
    c
}

fn losses(arch: &BaselineConfig, cfg: TrainConfig, data: model::GraspDataset) -> Vec<f64> {
    let mut t = BaselineTrainer::new("t", arch, cfg.clone(), data, &common::hand()).unwrap();
    (0..cfg.steps)
        .map(|_| t.train_step().unwrap().loss)
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// The epsilon loss on two grasps of one object falls from about 1.3 to below 0.4 in 200 updates
/// (the schedule keeps `alpha_bar_T = 0.6`, so even memorised grasps need eps to be resolved at
/// `sqrt(1 - alpha_bar_0) = 0.01`: the loss does not reach 0 this fast).
#[test]
fn scene_diffuser_overfits_two_grasps() {
    let data = common::dataset(1, 1, 2, 128);
    let arch = BaselineConfig::SceneDiffuser(SceneDiffuserConfig::tiny(128));
    let mut cfg = config(3, 200, 5e-3);
    cfg.grasps_per_object = 32;
    cfg.lr.warmup = 10;
    let l = losses(&arch, cfg, data);
    let (first, last) = (mean(&l[..10]), mean(&l[l.len() - 30..]));
    println!("scenediffuser-tiny: loss {first:.4} -> {last:.4}");
    assert!(last < 0.4 && last < first / 3.0, "loss {first} -> {last}");
}

/// The cVAE's loss (weighted reconstruction + beta KL) on four grasps of one object falls below
/// 5 % of its start in 300 updates.
#[test]
fn ffhnet_overfits_four_grasps() {
    let data = common::dataset(2, 1, 4, 128);
    let arch = BaselineConfig::Ffhnet(FfhnetConfig {
        augment: false,
        ..FfhnetConfig::tiny(128)
    });
    let l = losses(&arch, config(4, 300, 3e-3), data);
    let (first, last) = (mean(&l[..10]), mean(&l[l.len() - 30..]));
    println!("ffhnet-tiny: loss {first:.4} -> {last:.4}");
    assert!(last < 0.05 * first, "loss {first} -> {last}");
}

#[test]
fn runs_are_deterministic_by_seed() {
    let data = common::dataset(3, 3, 5, 128);
    for arch in [
        BaselineConfig::SceneDiffuser(SceneDiffuserConfig::tiny(128)),
        BaselineConfig::Ffhnet(FfhnetConfig::tiny(128)),
    ] {
        let mut cfg = config(5, 3, 1e-3);
        cfg.objects_per_batch = 3;
        cfg.grasps_per_object = 3;
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| losses(&arch, cfg.clone(), data.clone()))
        };
        let a = on(1);
        assert_eq!(a, on(3), "{}", arch.kind());
        cfg.seed = 6;
        assert_ne!(a, losses(&arch, cfg, data.clone()), "{}", arch.kind());
    }
}

#[test]
fn bad_training_settings_are_refused() {
    let data = common::dataset(4, 1, 2, 128);
    let arch = BaselineConfig::SceneDiffuser(SceneDiffuserConfig::tiny(128));
    let hand = common::hand();
    let mut cfg = config(1, 2, 1e-3);
    cfg.grasps_per_object = 0;
    assert!(BaselineTrainer::new("t", &arch, cfg, data.clone(), &hand).is_err());
    let mut cfg = config(1, 2, 1e-3);
    cfg.lr.peak = f64::NAN;
    assert!(BaselineTrainer::new("t", &arch, cfg, data.clone(), &hand).is_err());
    // clouds smaller than the model's
    let big = BaselineConfig::SceneDiffuser(SceneDiffuserConfig::tiny(256));
    let err = BaselineTrainer::new("t", &big, config(1, 2, 1e-3), data, &hand)
        .err()
        .unwrap();
    assert!(err.to_string().contains("at least 256 points"), "{err}");
    let t = BaselineTrainer::new(
        "t",
        &arch,
        config(1, 2, 1e-3),
        common::dataset(4, 1, 2, 128),
        &hand,
    )
    .unwrap();
    assert_eq!(t.parameter_count(), t.model().parameter_count());
}

/// A run checkpointed after 3 of 6 updates and resumed in a fresh trainer ends with the same
/// metrics, weights and samples as the uninterrupted run, for both baselines; a resume on
/// differently normalised data is refused.
#[test]
fn resumed_runs_match_uninterrupted_ones() {
    let data = common::dataset(8, 2, 6, 128);
    let hand = common::hand();
    let cloud = common::cloud(&mut common::rng(9), 128, [0.0, 0.0, 0.0]);
    for arch in [
        BaselineConfig::SceneDiffuser(SceneDiffuserConfig::tiny(128)),
        BaselineConfig::Ffhnet(FfhnetConfig::tiny(128)),
    ] {
        let mut cfg = config(7, 6, 1e-3);
        cfg.objects_per_batch = 2;
        cfg.grasps_per_object = 3;
        let whole = common::tmp(&format!("whole-{}", arch.kind()));
        let mut t = BaselineTrainer::new("t", &arch, cfg.clone(), data.clone(), &hand).unwrap();
        t.run(&whole, &mut model::progress::Silent).unwrap();
        let expected = t.into_generator().unwrap();

        let split = common::tmp(&format!("split-{}", arch.kind()));
        let mut t = BaselineTrainer::new("t", &arch, cfg.clone(), data.clone(), &hand).unwrap();
        for _ in 0..3 {
            t.train_step().unwrap();
        }
        t.save(&split).unwrap();
        drop(t);
        let mut t = BaselineTrainer::resume(&split, data.clone(), &hand).unwrap();
        assert_eq!(t.step(), 3);
        t.run(&split, &mut model::progress::Silent).unwrap();
        let resumed = t.into_generator().unwrap();

        let csv = |d: &std::path::Path| std::fs::read_to_string(d.join("metrics.csv")).unwrap();
        let losses = |d: &std::path::Path| -> Vec<String> {
            csv(d)
                .lines()
                .map(|l| l.rsplit_once(',').unwrap().0.to_string())
                .collect()
        };
        assert_eq!(losses(&whole), losses(&split), "{}", arch.kind());
        assert_eq!(
            expected.sample(&cloud, 3, 1).unwrap(),
            resumed.sample(&cloud, 3, 1).unwrap(),
            "{}",
            arch.kind()
        );

        let other = common::dataset(8, 2, 6, 128);
        let mut shifted = other.clone();
        shifted.normaliser.length_scale *= 2.0;
        let err = BaselineTrainer::resume(&split, shifted, &hand)
            .err()
            .unwrap();
        assert!(err.to_string().contains("normaliser"), "{err}");
        let _ = std::fs::remove_dir_all(whole);
        let _ = std::fs::remove_dir_all(split);
    }
}
