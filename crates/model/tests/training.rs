//! Training, checkpoints, resume and sampling on tiny synthetic data.

mod common;

use common::{hand, tiny_dataset as dataset, tiny_raw, tiny_train_config as config};
use hand::GraspSet;
use model::checkpoint::{Checkpoint, MODEL_FILE};
use model::pipeline::load_denoiser;
use model::progress::Silent;
use model::{
    GraspDataset, Guidance, ModelConfig, ModelError, Sampler, SamplerOptions, TrainConfig, Trainer,
};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("model-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn resume_replays_the_uninterrupted_run_bitwise() {
    let cfg = ModelConfig::tiny(64);
    let data = dataset(3, 5);
    let full_dir = tmp("full");
    let mut full = Trainer::new(&cfg, config(4), data.clone(), hand()).unwrap();
    let summary = full.run(&full_dir, &mut Silent).unwrap();
    assert_eq!(summary.losses.len(), 4);

    // a run killed after 2 updates (its last checkpoint), then resumed from disk
    let dir = tmp("killed");
    let mut first = Trainer::new(&cfg, config(4), data.clone(), hand()).unwrap();
    let mut losses = vec![
        first.train_step().unwrap().loss,
        first.train_step().unwrap().loss,
    ];
    first.save(&dir).unwrap();
    drop(first);
    let ckpt = Checkpoint::open(&dir).unwrap();
    assert_eq!(ckpt.meta.step, 2);
    let mut resumed = Trainer::resume(&ckpt, data, hand(), None).unwrap();
    losses.extend(resumed.run(&dir, &mut Silent).unwrap().losses);
    assert_eq!(losses, summary.losses, "resumed losses differ");

    // the final EMA weights agree bit for bit
    let a = Checkpoint::open(&full_dir)
        .unwrap()
        .tensors(MODEL_FILE)
        .unwrap();
    let b = Checkpoint::open(&dir).unwrap().tensors(MODEL_FILE).unwrap();
    assert_eq!(a.len(), b.len());
    for (k, t) in &a {
        let x = t.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let y = b[k].flatten_all().unwrap().to_vec1::<f32>().unwrap();
        assert_eq!(x, y, "{k}");
    }
    // the metrics file holds one row per update
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 2,
        "the resumed run rewrote rows 1-2 away? {csv}"
    );
    let _ = std::fs::remove_dir_all(full_dir);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn tiny_model_overfits_tiny_dataset() {
    let mut cfg = ModelConfig::tiny(64);
    cfg.mv_channels = 8;
    cfg.s_channels = 32;
    let data = dataset(1, 2);
    let mut tc = TrainConfig::new(3, 300);
    tc.objects_per_batch = 1;
    tc.grasps_per_object = 32;
    tc.lr.peak = 5e-3;
    tc.lr.warmup = 10;
    tc.checkpoint_every = 0;
    let mut t = Trainer::new(&cfg, tc, data, hand()).unwrap();
    let losses: Vec<f64> = (0..300).map(|_| t.train_step().unwrap().loss).collect();
    let head = losses[..20].iter().sum::<f64>() / 20.0;
    let tail = losses[280..].iter().sum::<f64>() / 20.0;
    eprintln!("overfit: mean loss {head:.4} -> {tail:.4}");
    assert!(tail < head / 3.0, "loss {head} -> {tail}");
}

/// `d/dg 1/2 |q - q*|^2` on the joints only.
struct PullJoints(Vec<f32>);

impl Guidance for PullJoints {
    fn dof(&self) -> usize {
        self.0.len()
    }

    fn grad(&self, grasps: &GraspSet) -> model::Result<GraspSet> {
        let mut out = GraspSet::new(grasps.dof());
        for g in grasps {
            let d: Vec<f64> = (0..g.len())
                .map(|i| {
                    if i >= 9 {
                        g[i] - f64::from(self.0[i - 9])
                    } else {
                        0.0
                    }
                })
                .collect();
            out.push(&d)?;
        }
        Ok(out)
    }
}

#[test]
fn guidance_descends_the_loss_and_checkpoints_load() {
    let cfg = ModelConfig::tiny(64);
    let raw = tiny_raw(1, 1, 4, 64);
    let norm = GraspDataset::fit_normaliser(&raw, hand().limits()).unwrap();
    let data = GraspDataset::new(&raw, norm.clone()).unwrap();
    let dir = tmp("sample");
    let mut t = Trainer::new(&cfg, config(1), data, hand()).unwrap();
    t.run(&dir, &mut Silent).unwrap();
    let ckpt = Checkpoint::open(&dir).unwrap();
    let model = load_denoiser(&ckpt, hand()).unwrap();
    let sampler = Sampler::new(&model, &norm).unwrap();
    let target: Vec<f32> = norm
        .joint_lower
        .iter()
        .zip(&norm.joint_upper)
        .map(|(lo, hi)| (lo + 0.3 * (hi - lo)) as f32)
        .collect();
    let dist = |g: &GraspSet| {
        g.iter()
            .map(|g| {
                g[9..]
                    .iter()
                    .zip(&target)
                    .map(|(a, b)| (a - *b as f64).powi(2))
                    .sum::<f64>()
            })
            .sum::<f64>()
            .sqrt()
    };
    let mut opts = SamplerOptions::ancestral(3, 4);
    let plain = sampler.sample(&raw[0].cloud, &opts, None).unwrap();
    opts.guidance = 0.5;
    let pull = PullJoints(target.clone());
    let guided = sampler.sample(&raw[0].cloud, &opts, Some(&pull)).unwrap();
    eprintln!(
        "joint distance to target: plain {:.3}, guided {:.3}",
        dist(&plain),
        dist(&guided)
    );
    assert!(dist(&guided) < 0.1 * dist(&plain));
    // same seed, same samples
    opts.guidance = 0.0;
    assert_eq!(sampler.sample(&raw[0].cloud, &opts, None).unwrap(), plain);
    // outputs are valid grasps: orthonormal columns
    for g in &plain {
        let a = &g[3..6];
        let b = &g[6..9];
        let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
        assert!(dot.abs() < 1e-6);
    }
    // a non-finite physics gradient leaves that grasp unguided: all-NaN guidance = no guidance
    opts.guidance = 0.5;
    let nan = NanGradient;
    assert_eq!(
        sampler.sample(&raw[0].cloud, &opts, Some(&nan)).unwrap(),
        plain
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// A gradient that is NaN everywhere (a penalty simulation that overflowed).
struct NanGradient;

impl Guidance for NanGradient {
    fn dof(&self) -> usize {
        24
    }

    fn grad(&self, grasps: &GraspSet) -> model::Result<GraspSet> {
        Ok(GraspSet::from_flat(
            grasps.dof(),
            vec![f64::NAN; grasps.as_flat().len()],
        )?)
    }
}

#[test]
fn bad_checkpoints_are_clear_errors() {
    let cfg = ModelConfig::tiny(64);
    let dir = tmp("bad");
    let mut t = Trainer::new(&cfg, config(1), dataset(1, 2), hand()).unwrap();
    t.run(&dir, &mut Silent).unwrap();
    let ckpt_dir = dir.join("checkpoint");

    // wrong shape: the config claims wider layers than the weights have
    let cfg_path = ckpt_dir.join("config.json");
    let original = std::fs::read_to_string(&cfg_path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&original).unwrap();
    v["model"]["mv_channels"] = serde_json::json!(6);
    std::fs::write(&cfg_path, v.to_string()).unwrap();
    let err = load_denoiser(&Checkpoint::open(&dir).unwrap(), hand()).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ModelError::Checkpoint { .. }), "{msg}");
    assert!(
        msg.contains("model.safetensors") && msg.contains("has shape"),
        "{msg}"
    );
    std::fs::write(&cfg_path, &original).unwrap();

    // a normaliser that cannot be, and another hand, are named as such
    let mut v: serde_json::Value = serde_json::from_str(&original).unwrap();
    v["normaliser"]["length_scale"] = serde_json::json!(0.0);
    std::fs::write(&cfg_path, v.to_string()).unwrap();
    let msg = Checkpoint::open(&dir).unwrap_err().to_string();
    assert!(
        msg.contains("config.json")
            && msg.contains("invalid normaliser")
            && msg.contains("length scale"),
        "{msg}"
    );
    let mut v: serde_json::Value = serde_json::from_str(&original).unwrap();
    v["hand"] = serde_json::json!("allegro");
    std::fs::write(&cfg_path, v.to_string()).unwrap();
    let msg = load_denoiser(&Checkpoint::open(&dir).unwrap(), hand())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("\"allegro\"") && msg.contains("\"shadowhand\""),
        "{msg}"
    );
    std::fs::write(&cfg_path, &original).unwrap();

    // corrupt file
    std::fs::write(ckpt_dir.join(MODEL_FILE), b"not a safetensors file").unwrap();
    let err = load_denoiser(&Checkpoint::open(&dir).unwrap(), hand()).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("model.safetensors") && msg.contains("corrupt"),
        "{msg}"
    );

    // corrupt config, missing checkpoint
    std::fs::write(&cfg_path, "{").unwrap();
    assert!(matches!(
        Checkpoint::open(&dir),
        Err(ModelError::Checkpoint { .. })
    ));
    assert!(matches!(
        Checkpoint::open(&tmp("none")),
        Err(ModelError::Checkpoint { .. })
    ));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_inputs_are_typed_errors() {
    let cfg = ModelConfig::tiny(64);
    let data = dataset(1, 2);
    let t = Trainer::new(&cfg, config(1), data.clone(), hand()).unwrap();
    let m = t.model();
    let tokens = m.encode(&data.objects[0].cloud).unwrap();
    let x = data.objects[0].grasps[0].clone();
    assert!(matches!(
        m.predict_noise(&tokens, &x[..10], &[0]),
        Err(ModelError::Shape { .. })
    ));
    let mut nan = x.clone();
    nan[4] = f32::NAN;
    assert!(matches!(
        m.predict_noise(&tokens, &nan, &[0]),
        Err(ModelError::NonFinite { .. })
    ));
    assert!(matches!(
        m.predict_noise(&tokens, &x, &[100]),
        Err(ModelError::Config { .. })
    ));
    assert!(matches!(
        m.encode(&[[0.0; 3]; 4]),
        Err(ModelError::Shape { .. })
    ));
    let mut bad = ModelConfig::tiny(64);
    bad.encoder_samples = vec![128];
    bad.encoder_blocks = vec![1];
    assert!(matches!(bad.validate(), Err(ModelError::Config { .. })));
    let mut tc = config(1);
    tc.grasps_per_object = 0;
    assert!(Trainer::new(&cfg, tc, data, hand()).is_err());
}
