//! The FFHNet-like cVAE: the KL term against the closed form, the loss weights, shapes,
//! determinism by seed.

mod common;

use baselines::ffhnet::kl_divergence;
use baselines::{FfhnetConfig, FfhnetLike, GraspGenerator};
use candle_core::{DType, Device, Tensor};

/// `KL(N(m, s^2) || N(0, 1)) = ln(1 / s) + (s^2 + m^2) / 2 - 1/2` per dimension, from the
/// general two-Gaussian formula `ln(s2 / s1) + (s1^2 + (m1 - m2)^2) / (2 s2^2) - 1/2`.
fn kl_closed_form(mu: &[f64], sigma: &[f64]) -> f64 {
    mu.iter()
        .zip(sigma)
        .map(|(&m, &s)| (1.0 / s).ln() + (s * s + m * m) / 2.0 - 0.5)
        .sum()
}

#[test]
fn kl_term_matches_the_closed_form() {
    let mut r = common::rng(4);
    use rand::Rng;
    let (b, d) = (6, 5);
    let mu: Vec<f64> = (0..b * d).map(|_| r.random_range(-2.0..2.0)).collect();
    let sigma: Vec<f64> = (0..b * d).map(|_| r.random_range(0.1..3.0)).collect();
    let logvar: Vec<f64> = sigma.iter().map(|s| 2.0 * s.ln()).collect();
    let t = |v: &[f64]| Tensor::from_vec(v.to_vec(), (b, d), &Device::Cpu).unwrap();
    let kl = kl_divergence(&t(&mu), &t(&logvar))
        .unwrap()
        .to_vec1::<f64>()
        .unwrap();
    assert_eq!(kl.len(), b);
    for i in 0..b {
        let want = kl_closed_form(&mu[i * d..(i + 1) * d], &sigma[i * d..(i + 1) * d]);
        assert!((kl[i] - want).abs() < 1e-12, "row {i}: {} vs {want}", kl[i]);
        assert!(kl[i] > 0.0);
    }
    let zero = kl_divergence(&t(&vec![0.0; b * d]), &t(&vec![0.0; b * d]))
        .unwrap()
        .to_vec1::<f64>()
        .unwrap();
    assert!(
        zero.iter().all(|&k| k == 0.0),
        "KL(N(0, I) || N(0, I)) = {zero:?}"
    );
}

#[test]
fn loss_is_the_weighted_reconstruction_plus_beta_kl() {
    let data = common::dataset(1, 1, 3, 128);
    let norm = data.normaliser.clone();
    let cfg = FfhnetConfig {
        augment: false,
        kl_weight: 0.25,
        ..FfhnetConfig::tiny(128)
    };
    let m = FfhnetLike::new("ffhnet-tiny", &cfg, &norm, 3).unwrap();
    let obj = &data.objects[0];
    let bps = m.net().encode(&obj.cloud).unwrap();
    let x = Tensor::from_vec(obj.grasps.concat(), (3, obj.grasps[0].len()), &Device::Cpu).unwrap();
    let noise = Tensor::zeros((3, cfg.latent), DType::F32, &Device::Cpu).unwrap();
    let l = m.net().loss(&bps, &x, &noise).unwrap();
    let (mu, logvar) = m.net().encode_grasps(&bps, &x).unwrap();
    // zero noise: z = mu exactly
    let xh = m.net().decode(&bps, &mu).unwrap().to_vec2::<f32>().unwrap();
    let jac = norm.jacobian_diagonal();
    let mut rec = 0.0;
    for (row, g) in xh.iter().zip(&obj.grasps) {
        for i in 0..33 {
            // each group's mean, as FFHNet's MSELoss terms
            let w = match i {
                0..3 => 100.0 / 3.0,
                3..9 => 1.0 / 6.0,
                _ => 10.0 / 24.0,
            } * jac[i]
                * jac[i];
            rec += w * f64::from(row[i] - g[i]).powi(2);
        }
    }
    let scalar = |t: &Tensor| f64::from(t.to_scalar::<f32>().unwrap());
    assert!(
        (scalar(&l.rec) - rec).abs() < 1e-4 * rec,
        "{} vs {rec}",
        scalar(&l.rec)
    );
    let kl = scalar(&kl_divergence(&mu, &logvar).unwrap().sum_all().unwrap());
    assert!((scalar(&l.kl) - kl).abs() < 1e-5 * (1.0 + kl));
    assert!((scalar(&l.total) - (rec + 0.25 * kl)).abs() < 1e-4 * (rec + kl));
}

#[test]
fn samples_have_the_grasp_shape_and_follow_the_seed() {
    let data = common::dataset(2, 1, 4, 256);
    let m = FfhnetLike::new("ffhnet-tiny", &FfhnetConfig::tiny(256), &data.normaliser, 1).unwrap();
    let cloud = common::cloud(&mut common::rng(9), 256, [0.02, 0.0, 0.1]);
    let a = m.sample(&cloud, 300, 5).unwrap();
    assert_eq!(a.len(), 300);
    assert!(a
        .iter()
        .all(|g| g.len() == 33 && g.iter().all(|v| v.is_finite())));
    // orthonormal rotation columns, joints within the limits
    let l = common::hand().limits().clone();
    for g in &a {
        let (c0, c1) = (&g[3..6], &g[6..9]);
        let dot: f64 = c0.iter().zip(c1).map(|(x, y)| x * y).sum();
        let n0: f64 = c0.iter().map(|x| x * x).sum();
        assert!(dot.abs() < 1e-9 && (n0 - 1.0).abs() < 1e-9);
        for (q, (lo, hi)) in g[9..].iter().zip(l.lower.iter().zip(&l.upper)) {
            assert!(q >= lo && q <= hi);
        }
    }
    assert_eq!(a, m.sample(&cloud, 300, 5).unwrap());
    assert_ne!(a, m.sample(&cloud, 300, 6).unwrap());
    // the first grasps do not depend on how many are drawn after them (up to rounding)
    for (x, y) in a.iter().zip(&m.sample(&cloud, 10, 5).unwrap()) {
        assert!(
            x.iter().zip(y).all(|(u, v)| (u - v).abs() < 1e-5),
            "{x:?} vs {y:?}"
        );
    }
    assert!(m.sample(&cloud, 0, 5).unwrap().is_empty());
    assert!(
        m.iterative().is_none(),
        "the cVAE is one-shot: no guidance hook"
    );
    assert!(m.sample(&[], 4, 5).is_err());
    assert!(m.sample(&[[f64::NAN, 0.0, 0.0]], 4, 5).is_err());
    // same seed, same parameters
    let again = FfhnetLike::new("x", &FfhnetConfig::tiny(256), &data.normaliser, 1).unwrap();
    assert_eq!(a, again.sample(&cloud, 300, 5).unwrap());
}
