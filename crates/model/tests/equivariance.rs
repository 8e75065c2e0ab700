//! The epsilon network is SE(3)-equivariant (the contract of `model::denoiser`): for a random
//! screw motion applied to the object cloud and the noisy grasp, eps_t, eps_a, eps_b rotate by its
//! rotation and eps_q stays, to relative error <= 1e-4 in f32 (untrained, randomly initialised
//! network), with and without keypoint tokens and their surface features. The same test fails for
//! a reflection (symmetry breaking is on), and the outputs do change under the motion (so the
//! check is not vacuous).
//!
//! The error is f32 rounding, and it grows with the size of the normalised coordinates: GATr's
//! distance logits `-|p_q - p_k|^2` are computed as `|p_q|^2 + |p_k|^2 - 2 p_q . p_k`, which
//! cancels. For this scene with keypoints, scales s = 1, 0.3 and 0.1 m gave errors 1.1e-6,
//! 1.1e-5 and 1.3e-4, while jittering the inputs by 1e-7 moved the output by only 1.4e-7, so the
//! network is not ill-conditioned. The test runs at s = 0.3, where the scene spans about +-1
//! normalised unit.

mod common;

use candle_core::{DType, Device};
use common::{cloud, grasp, hand, move_grasp, normaliser, rel_err, rng};
use gatr::ParamStore;
use model::normalise::centroid;
use model::{GraspDenoiser, ModelConfig};
use pga::Versor;

/// eps for the object-frame cloud and grasps (normalised about the cloud's centroid), flat f64.
fn eps(model: &GraspDenoiser, cloud: &[[f64; 3]], grasps: &[Vec<f64>], t: &[usize]) -> Vec<f64> {
    let norm = normaliser(0.3);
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
    (keypoints, surface): (bool, bool),
    draw: &dyn Fn(&mut rand_chacha::ChaCha8Rng) -> Versor<f64>,
) -> (f64, f64) {
    let mut cfg = ModelConfig::tiny(64);
    cfg.keypoints = keypoints;
    cfg.surface = surface;
    let store = ParamStore::new(5);
    let model = GraspDenoiser::new(
        store.var_builder(DType::F32, &Device::Cpu),
        &cfg,
        &normaliser(0.3),
        Some(hand()),
    )
    .unwrap();
    let mut r = rng(7);
    let centre = [0.3, -0.2, 0.1];
    let cl = cloud(&mut r, 64, centre);
    // root placed so that the hand's reference point (not its root) lies near the object, as in
    // the data: the keypoints then sit at the object's scale
    let norm = normaliser(0.3);
    let grasps: Vec<Vec<f64>> = (0..3)
        .map(|_| {
            let mut g = grasp(&mut r, centre);
            let shift = norm.reference_shift(&g[3..9]);
            (0..3).for_each(|a| g[a] -= shift[a]);
            g
        })
        .collect();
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
    for variant in [(false, false), (true, false), (true, true)] {
        let (err, change) = check(variant, &|r| Versor::random_motion(r));
        eprintln!(
            "keypoints, surface {variant:?}: SE(3) error {err:.2e}, output change {change:.2e}"
        );
        assert!(
            err <= 1e-4,
            "keypoints, surface {variant:?}: equivariance error {err}"
        );
        assert!(
            change > 1e-2,
            "keypoints, surface {variant:?}: output barely changed ({change})"
        );
    }
}

#[test]
fn denoiser_is_not_mirror_equivariant() {
    let (err, _) = check((false, false), &|r| Versor::random_reflections(r, 1));
    eprintln!("reflection error {err:.2e}");
    assert!(
        err > 1e-2,
        "a reflection should break equivariance, error {err}"
    );
}
