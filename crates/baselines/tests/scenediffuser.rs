//! The SceneDiffuser-like DDPM: shapes, determinism by seed, parameter counts against the published
//! sizes
//! and GAGrasp, and the symmetry it has (translations, through the shared centroid frame) and
//! the one it lacks (rotations: why the paper's out-of-distribution poses hurt it).

mod common;

use baselines::{GagraspGenerator, GraspGenerator, SceneDiffuserConfig, SceneDiffuserLike};
use model::ModelConfig;

#[test]
fn samples_have_the_grasp_shape_and_follow_the_seed() {
    let data = common::dataset(1, 1, 4, 256);
    let cfg = SceneDiffuserConfig::tiny(256);
    let m = SceneDiffuserLike::new("sd-tiny", &cfg, &data.normaliser, 2).unwrap();
    let cloud = common::cloud(&mut common::rng(3), 256, [0.0, 0.05, 0.0]);
    let a = m.sample(&cloud, 5, 11).unwrap();
    assert_eq!(a.len(), 5);
    for g in &a {
        assert_eq!(g.len(), 33);
        let (c0, c1) = (&g[3..6], &g[6..9]);
        let dot: f64 = c0.iter().zip(c1).map(|(x, y)| x * y).sum();
        assert!(dot.abs() < 1e-9, "rotation columns not orthogonal: {dot}");
    }
    assert_eq!(a, m.sample(&cloud, 5, 11).unwrap());
    assert_ne!(a, m.sample(&cloud, 5, 12).unwrap());
    let again = SceneDiffuserLike::new("sd-tiny", &cfg, &data.normaliser, 2).unwrap();
    assert_eq!(a, again.sample(&cloud, 5, 11).unwrap());
    let other = SceneDiffuserLike::new("sd-tiny", &cfg, &data.normaliser, 3).unwrap();
    assert_ne!(a, other.sample(&cloud, 5, 11).unwrap());
    assert!(m.sample(&cloud, 0, 1).unwrap().is_empty());
    let err = m.sample(&cloud[..100], 2, 1).unwrap_err();
    assert!(err.to_string().contains("at least 256 points"), "{err}");
    let mut nan = cloud.clone();
    nan[7][1] = f64::NAN;
    assert!(m.sample(&nan, 2, 1).is_err());
    assert!(m.iterative().is_some());
}

/// Batches larger than `model::INFERENCE_CHUNK` run in chunks on rayon's workers: the grasps are
/// the same bits on one thread as on three.
#[test]
fn samples_do_not_depend_on_the_thread_count() {
    let data = common::dataset(1, 1, 4, 256);
    let m = SceneDiffuserLike::new(
        "sd-tiny",
        &SceneDiffuserConfig::tiny(256),
        &data.normaliser,
        2,
    )
    .unwrap();
    let cloud = common::cloud(&mut common::rng(5), 256, [0.0, 0.0, 0.02]);
    let n = 2 * model::INFERENCE_CHUNK + 3;
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| m.sample(&cloud, n, 9).unwrap())
    };
    let one = on(1);
    assert_eq!(one.len(), n);
    assert_eq!(one, on(3));
}

/// Parameter counts by building the networks. Huang et al. 2023: SceneDiffuser's denoiser about
/// 22.62 M and PointNet++ about 0.35 M (23.0 M); the matched model within 10 % of GAGrasp's
/// default network, the small one within 10 % of the shipped network (small, with keypoint tokens
/// and surface features).
#[test]
fn parameter_counts_match_scene_diffuser_and_gagrasp() {
    let norm = common::normaliser(0.1);
    let full = SceneDiffuserLike::new(
        "scenediffuser",
        &SceneDiffuserConfig::scene_diffuser(),
        &norm,
        0,
    )
    .unwrap()
    .parameter_count();
    assert!(
        (full as f64 - 23.0e6).abs() < 0.03 * 23.0e6,
        "scenediffuser has {full} parameters"
    );
    let shipped = ModelConfig {
        keypoints: true,
        surface: true,
        ..ModelConfig::small()
    };
    for (config, gagrasp_config, what) in [
        (
            SceneDiffuserConfig::matched(),
            ModelConfig::default(),
            "GAGrasp's default",
        ),
        (SceneDiffuserConfig::small(), shipped, "the shipped GAGrasp"),
    ] {
        let gagrasp =
            GagraspGenerator::untrained("gagrasp", &gagrasp_config, &norm, Some(common::hand()), 0)
                .unwrap()
                .parameter_count();
        let baseline = SceneDiffuserLike::new("sd", &config, &norm, 0)
            .unwrap()
            .parameter_count();
        let ratio = baseline as f64 / gagrasp as f64;
        assert!(
            (ratio - 1.0).abs() < 0.1,
            "{baseline} parameters against {what}'s {gagrasp}"
        );
    }
}

fn rel(a: &[f32], b: &[f32]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| f64::from(x - y).powi(2)).sum();
    let den: f64 = b.iter().map(|y| f64::from(*y).powi(2)).sum();
    (num / den).sqrt()
}

/// `eps(R x, R O, t)` against `R eps(x, O, t)` (rotation parts rotated, joints unchanged): far
/// apart for the SceneDiffuser-like network, equal to float precision for GAGrasp's.
#[test]
fn rotating_the_object_does_not_rotate_the_noise_estimate() {
    use baselines::frame::{rotate_cloud, rotate_grasp};
    let data = common::dataset(5, 1, 4, 256);
    let norm = &data.normaliser;
    let obj = &data.objects[0];
    let mut r = common::rng(6);
    let x: Vec<f32> = obj.grasps.concat();
    let t = vec![10, 40, 70, 95];
    let sd = SceneDiffuserLike::new("sd", &SceneDiffuserConfig::tiny(256), norm, 1).unwrap();
    let ga = GagraspGenerator::untrained("ga", &ModelConfig::tiny(256), norm, None, 1).unwrap();
    let eps_sd = |cloud: &[[f32; 3]], x: &[f32]| -> Vec<f32> {
        let o = sd.net().encode(cloud).unwrap();
        let e = sd.net().predict_noise(&o, x, &t).unwrap();
        e.flatten_all().unwrap().to_vec1::<f32>().unwrap()
    };
    let eps_ga = |cloud: &[[f32; 3]], x: &[f32]| -> Vec<f32> {
        let o = ga.model().encode(cloud).unwrap();
        let e = ga.model().predict_noise(&o, x, &t).unwrap();
        e.flatten_all().unwrap().to_vec1::<f32>().unwrap()
    };
    for _ in 0..3 {
        let rot = common::rotation(&mut r);
        let cloud_r = rotate_cloud(&rot, &obj.cloud);
        let x_r: Vec<f32> = x.chunks(33).flat_map(|g| rotate_grasp(&rot, g)).collect();
        let rotate_eps = |e: Vec<f32>| -> Vec<f32> {
            e.chunks(33).flat_map(|g| rotate_grasp(&rot, g)).collect()
        };
        let sd_err = rel(&eps_sd(&cloud_r, &x_r), &rotate_eps(eps_sd(&obj.cloud, &x)));
        let ga_err = rel(&eps_ga(&cloud_r, &x_r), &rotate_eps(eps_ga(&obj.cloud, &x)));
        assert!(ga_err < 1e-3, "GAGrasp is equivariant: error {ga_err}");
        assert!(
            sd_err > 0.1,
            "the SceneDiffuser-like model is not: error {sd_err}"
        );
    }
}

/// Moving the object moves the samples with it: the centroid frame shared with GAGrasp makes the
/// model translation-equivariant although nothing else in it is.
#[test]
fn translating_the_object_translates_the_samples() {
    let data = common::dataset(7, 1, 4, 256);
    let m =
        SceneDiffuserLike::new("sd", &SceneDiffuserConfig::tiny(256), &data.normaliser, 4).unwrap();
    let cloud = common::cloud(&mut common::rng(8), 256, [0.0, 0.0, 0.0]);
    let v = [0.3, -0.2, 0.15];
    let moved: Vec<[f64; 3]> = cloud
        .iter()
        .map(|p| [p[0] + v[0], p[1] + v[1], p[2] + v[2]])
        .collect();
    let a = m.sample(&cloud, 4, 1).unwrap();
    let b = m.sample(&moved, 4, 1).unwrap();
    for (ga, gb) in a.iter().zip(&b) {
        for i in 0..33 {
            let want = ga[i] + if i < 3 { v[i] } else { 0.0 };
            assert!(
                (gb[i] - want).abs() < 1e-5,
                "component {i}: {} vs {want}",
                gb[i]
            );
        }
    }
}
