//! The epsilon network is SE(3)-equivariant (DESIGN.md "Equivariance contract"): for a random
//! screw motion applied to the object cloud and the noisy grasp, eps_t, eps_a, eps_b rotate by its
//! rotation and eps_q stays, to relative error <= 1e-4 in f32 (untrained, randomly initialised
//! network). The same test fails for a reflection (symmetry breaking is on), and the outputs do
//! change under the motion (so the check is not vacuous).

mod common;

use candle_core::{DType, Device};
use common::{cloud, grasp, hand, move_grasp, normaliser, rel_err, rng};
use gatr::ParamStore;
use model::normalise::centroid;
use model::{GraspDenoiser, ModelConfig};
use pga::Versor;

/// eps for the object-frame cloud and grasps (normalised about the cloud's centroid), flat f64.
fn eps(model: &GraspDenoiser, cloud: &[[f64; 3]], grasps: &[Vec<f64>], t: &[usize]) -> Vec<f64> {
    let norm = normaliser(0.1);
    let c = centroid(cloud);
    let pts: Vec<[f32; 3]> = cloud.iter().map(|&p| norm.normalise_point(p, c)).collect();
    let x: Vec<f32> = grasps
        .iter()
        .flat_map(|g| norm.normalise(g, c).unwrap())
        .collect();
    let tokens = model.encode(&pts).unwrap();
    model
        .predict_noise(&tokens, &x, t)
        .unwrap()
        .to_dtype(DType::F64)
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1::<f64>()
        .unwrap()
}

/// The expected eps after `u`: the three vectors transformed as directions, joints unchanged.
fn move_eps(u: &Versor<f64>, e: &[f64]) -> Vec<f64> {
    e.chunks_exact(33)
        .flat_map(|e| {
            let mut out = e.to_vec();
            for k in 0..3 {
                let v = [e[3 * k], e[3 * k + 1], e[3 * k + 2]];
                out[3 * k..3 * k + 3].copy_from_slice(&u.apply_direction(v));
            }
            out
        })
        .collect()
}

/// The worst equivariance error over `trials` versors drawn by `draw`, and the smallest relative
/// change of the output.
fn check(
    keypoints: bool,
    draw: &dyn Fn(&mut rand_chacha::ChaCha8Rng) -> Versor<f64>,
) -> (f64, f64) {
    let mut cfg = ModelConfig::tiny(64);
    cfg.keypoints = keypoints;
    let store = ParamStore::new(5);
    let model = GraspDenoiser::new(
        store.var_builder(DType::F32, &Device::Cpu),
        &cfg,
        &normaliser(0.1),
        Some(hand()),
    )
    .unwrap();
    let mut r = rng(7);
    let centre = [0.3, -0.2, 0.1];
    let cl = cloud(&mut r, 64, centre);
    let grasps: Vec<Vec<f64>> = (0..3).map(|_| grasp(&mut r, centre)).collect();
    let t = [0, 37, 99];
    let base = eps(&model, &cl, &grasps, &t);
    let (mut worst, mut change) = (0f64, f64::INFINITY);
    for _ in 0..3 {
        let u = draw(&mut r);
        let moved_cloud: Vec<[f64; 3]> = cl.iter().map(|&p| u.apply_point(p)).collect();
        let moved: Vec<Vec<f64>> = grasps.iter().map(|g| move_grasp(&u, g)).collect();
        let out = eps(&model, &moved_cloud, &moved, &t);
        worst = worst.max(rel_err(&out, &move_eps(&u, &base)));
        change = change.min(rel_err(&out, &base));
    }
    (worst, change)
}

#[test]
fn denoiser_is_se3_equivariant_f32() {
    for keypoints in [false, true] {
        let (err, change) = check(keypoints, &|r| Versor::random_motion(r));
        eprintln!("keypoints {keypoints}: SE(3) error {err:.2e}, output change {change:.2e}");
        assert!(
            err <= 1e-4,
            "keypoints {keypoints}: equivariance error {err}"
        );
        assert!(
            change > 1e-2,
            "keypoints {keypoints}: output barely changed ({change})"
        );
    }
}

#[test]
fn denoiser_is_not_mirror_equivariant() {
    let (err, _) = check(false, &|r| Versor::random_reflections(r, 1));
    eprintln!("reflection error {err:.2e}");
    assert!(
        err > 1e-2,
        "a reflection should break equivariance, error {err}"
    );
}
