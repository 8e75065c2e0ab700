//! Checkpoints: a saved and reloaded baseline samples bit for bit like the trained one; every
//! bad checkpoint (GAGrasp's, edited, truncated, NaN, another hand) is refused by name.

mod common;

use baselines::checkpoint::{self, CONFIG_FILE, DIR, MODEL_FILE};
use baselines::{BaselineConfig, FfhnetConfig, GraspGenerator, SceneDiffuserConfig};
use candle_core::{Device, Tensor};
use model::progress::Silent;
use model::TrainConfig;
use std::collections::HashMap;
use std::path::Path;

fn trained(arch: &BaselineConfig, name: &str, out: &Path) -> baselines::Baseline {
    let data = common::dataset(2, 2, 3, 128);
    let mut cfg = TrainConfig::new(1, 3);
    cfg.objects_per_batch = 2;
    cfg.grasps_per_object = 2;
    cfg.checkpoint_every = 2;
    let (summary, model) =
        baselines::train(data, name, arch, cfg, &common::hand(), out, &mut Silent).unwrap();
    assert_eq!(summary.losses.len(), 3);
    assert_eq!(summary.checkpoint, out.join(DIR));
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3, "{csv}");
    model
}

#[test]
fn reloaded_baselines_sample_bitwise_alike() {
    let cloud = common::cloud(&mut common::rng(4), 128, [0.0, 0.01, 0.0]);
    for (name, arch) in [
        (
            "sd",
            BaselineConfig::SceneDiffuser(SceneDiffuserConfig::tiny(128)),
        ),
        ("ffh", BaselineConfig::Ffhnet(FfhnetConfig::tiny(128))),
    ] {
        let out = common::tmp(&format!("roundtrip-{name}"));
        let model = trained(&arch, name, &out);
        let loaded = checkpoint::load(&out, &common::joint_names()).unwrap();
        assert_eq!(loaded.name(), name);
        assert_eq!(loaded.config(), arch);
        assert_eq!(loaded.parameter_count(), model.parameter_count());
        let (_, meta) = checkpoint::read_meta(&out).unwrap();
        assert_eq!(meta.step, 3);
        assert_eq!(meta.train.as_ref().map(|t| t.seed), Some(1));
        assert_eq!(
            model.sample(&cloud, 3, 8).unwrap(),
            loaded.sample(&cloud, 3, 8).unwrap(),
            "{name}"
        );
        // the checkpoint directory itself opens too
        assert!(checkpoint::load(&out.join(DIR), &common::joint_names()).is_ok());
        let _ = std::fs::remove_dir_all(out);
    }
}

fn expect_err(path: &Path, needle: &str) {
    let err = checkpoint::load(path, &common::joint_names())
        .err()
        .unwrap_or_else(|| {
            panic!(
                "{} loaded; expected an error about {needle}",
                path.display()
            )
        })
        .to_string();
    assert!(err.contains(needle), "error {err:?} lacks {needle:?}");
}

#[test]
fn bad_checkpoints_are_refused_with_the_reason() {
    let out = common::tmp("bad");
    let arch = BaselineConfig::SceneDiffuser(SceneDiffuserConfig::tiny(128));
    trained(&arch, "sd", &out);
    let dir = out.join(DIR);
    let cfg_path = dir.join(CONFIG_FILE);
    let model_path = dir.join(MODEL_FILE);
    let config = std::fs::read_to_string(&cfg_path).unwrap();
    let weights = std::fs::read(&model_path).unwrap();
    let restore = || {
        std::fs::write(&cfg_path, &config).unwrap();
        std::fs::write(&model_path, &weights).unwrap();
    };

    expect_err(&out.join("nowhere"), "no config.json");

    // a wider network than the weights: a shape error naming the tensor
    let mut v: serde_json::Value = serde_json::from_str(&config).unwrap();
    v["baseline"]["d_model"] = serde_json::json!(128);
    std::fs::write(&cfg_path, v.to_string()).unwrap();
    expect_err(&out, "has shape");
    restore();

    // another kind under the same weights
    let mut v: serde_json::Value = serde_json::from_str(&config).unwrap();
    let mut ffh = serde_json::to_value(BaselineConfig::Ffhnet(FfhnetConfig::tiny(128))).unwrap();
    ffh["kind"] = serde_json::json!("ffhnet");
    v["baseline"] = ffh;
    std::fs::write(&cfg_path, v.to_string()).unwrap();
    expect_err(&out, "of the ffhnet model is missing");
    restore();

    // an unknown kind, a newer format, truncated JSON
    std::fs::write(&cfg_path, config.replace("\"scene_diffuser\"", "\"unet\"")).unwrap();
    expect_err(&out, "invalid baseline config");
    std::fs::write(&cfg_path, config.replace("\"format\": 1", "\"format\": 9")).unwrap();
    expect_err(&out, "format 9");
    std::fs::write(&cfg_path, &config[..config.len() / 2]).unwrap();
    expect_err(&out, "invalid JSON");
    restore();

    // another hand
    let err = checkpoint::load(&out, &["J1".to_string()]).err().unwrap();
    assert!(err.to_string().contains("trained for joints"), "{err}");

    // weights: missing file, truncated, NaN, an extra tensor
    std::fs::remove_file(&model_path).unwrap();
    expect_err(&out, "file missing");
    std::fs::write(&model_path, &weights[..weights.len() / 2]).unwrap();
    expect_err(&out, "corrupt safetensors");
    let mut tensors: HashMap<String, Tensor> =
        candle_core::safetensors::load_buffer(&weights, &Device::Cpu).unwrap();
    let key = tensors.keys().min().unwrap().clone();
    let nan = (tensors[&key].ones_like().unwrap() * f64::NAN).unwrap();
    let good = tensors.insert(key.clone(), nan).unwrap();
    candle_core::safetensors::save(&tensors, &model_path).unwrap();
    expect_err(&out, "NaN");
    tensors.insert(key, good);
    tensors.insert(
        "extra.weight".into(),
        Tensor::zeros(3, candle_core::DType::F32, &Device::Cpu).unwrap(),
    );
    candle_core::safetensors::save(&tensors, &model_path).unwrap();
    expect_err(&out, "extra.weight is not a parameter");
    restore();
    assert!(checkpoint::load(&out, &common::joint_names()).is_ok());
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn a_gagrasp_checkpoint_is_named_as_such() {
    let out = common::tmp("gagrasp");
    let data = common::dataset(3, 1, 2, 64);
    let trainer = model::Trainer::new(
        &model::ModelConfig::tiny(64),
        TrainConfig::new(0, 1),
        data,
        common::hand(),
    )
    .unwrap();
    trainer.save(&out).unwrap();
    expect_err(&out, "GAGrasp checkpoint");
    // and GagraspGenerator opens it, counting the same parameters
    let g = baselines::GagraspGenerator::open("gagrasp", &out, common::hand()).unwrap();
    assert_eq!(g.parameter_count(), trainer.parameter_count());
    assert_eq!(g.cloud_points(), 64);
    let _ = std::fs::remove_dir_all(out);
}
