//! DDPM schedule identities and the forward / reverse process consistency (f64 arithmetic).

use model::ddpm::quadratic_timesteps;
use model::{BetaSchedule, Ddpm, NoiseSchedule, ReverseVariance, SamplingMethod};

#[test]
fn linear_schedule_matches_scene_diffuser() {
    let s = NoiseSchedule::scene_diffuser();
    assert_eq!(s.steps(), 100);
    assert!((s.beta(0) - 1e-4).abs() < 1e-15);
    assert!((s.beta(99) - 1e-2).abs() < 1e-15);
    assert!((s.beta(50) - (1e-4 + 50.0 * (1e-2 - 1e-4) / 99.0)).abs() < 1e-15);
    // alpha_bar_t = prod (1 - beta_s), computed independently in log space
    let mut log = 0.0;
    for t in 0..100 {
        log += (1.0 - (1e-4 + t as f64 * (1e-2 - 1e-4) / 99.0)).ln();
        assert!((s.alpha_bar(t) - log.exp()).abs() < 1e-12, "t = {t}");
    }
    // bounds: exp(-sum b - sum b^2) < alpha_bar_99 < exp(-sum b), sum b = 0.505
    let sum_b: f64 = (0..100).map(|t| s.beta(t)).sum();
    let sum_b2: f64 = (0..100).map(|t| s.beta(t).powi(2)).sum();
    assert!((sum_b - 0.505).abs() < 1e-12);
    let ab = s.alpha_bar(99);
    assert!((-sum_b - sum_b2).exp() < ab && ab < (-sum_b).exp(), "{ab}");
}

#[test]
fn cosine_schedule_reaches_noise() {
    let s = NoiseSchedule::new(100, BetaSchedule::Cosine { s: 0.008 }).unwrap();
    assert!(s.alpha_bar(0) > 0.999);
    assert!(s.alpha_bar(99) < 1e-3);
    for t in 1..100 {
        assert!(s.alpha_bar(t) < s.alpha_bar(t - 1));
    }
}

#[test]
fn bad_schedules_are_errors() {
    assert!(NoiseSchedule::new(
        0,
        BetaSchedule::Linear {
            start: 1e-4,
            end: 1e-2
        }
    )
    .is_err());
    assert!(NoiseSchedule::new(
        10,
        BetaSchedule::Linear {
            start: 0.0,
            end: 1e-2
        }
    )
    .is_err());
    assert!(NoiseSchedule::new(
        10,
        BetaSchedule::Linear {
            start: 0.5,
            end: 1.5
        }
    )
    .is_err());
    assert!(NoiseSchedule::new(10, BetaSchedule::Cosine { s: f64::NAN }).is_err());
}

#[test]
fn posterior_is_gaussian_conditioning() {
    let s = NoiseSchedule::scene_diffuser();
    for t in 1..100 {
        // q(x_{t-1} | x_0) = N(sqrt(ab') x0, 1 - ab'), q(x_t | x_{t-1}) = N(sqrt(a) x_{t-1}, beta):
        // the posterior precision is 1 / (1 - ab') + a / beta
        let (ab_prev, a, b) = (s.alpha_bar_prev(t), s.alpha(t), s.beta(t));
        let var = 1.0 / (1.0 / (1.0 - ab_prev) + a / b);
        assert!(
            (s.posterior_variance(t) - var).abs() <= 1e-12 * var.max(1e-12),
            "t = {t}"
        );
        let (c0, ct) = s.posterior_mean_coefs(t);
        assert!(
            (c0 - var * ab_prev.sqrt() / (1.0 - ab_prev)).abs() < 1e-10,
            "t = {t}"
        );
        assert!((ct - var * a.sqrt() / b).abs() < 1e-10, "t = {t}");
    }
    assert_eq!(s.posterior_variance(0), 0.0);
}

#[test]
fn eps_form_mean_equals_x0_form_mean() {
    let ddpm = Ddpm::new(NoiseSchedule::scene_diffuser(), ReverseVariance::Posterior);
    let s = ddpm.schedule();
    let x0 = [0.3f32, -1.2, 0.7, 2.0];
    let eps = [1.1f32, -0.4, 0.05, -2.2];
    for t in [0usize, 1, 17, 50, 99] {
        let xt = ddpm.q_sample(&x0, t, &eps);
        // q_sample then predict_x0 with the true noise recovers x0
        let back = ddpm.predict_x0(&xt, t, &eps);
        for (a, b) in back.iter().zip(&x0) {
            assert!((a - b).abs() < 1e-4, "t = {t}: {a} vs {b}");
        }
        // eq. 7's eps form of the mean equals c0 x0 + ct x_t
        let mean = ddpm.posterior_mean(&xt, t, &eps);
        let (c0, ct) = s.posterior_mean_coefs(t);
        for i in 0..4 {
            let want = c0 * x0[i] as f64 + ct * xt[i] as f64;
            assert!(
                (mean[i] as f64 - want).abs() < 1e-4,
                "t = {t}: {} vs {want}",
                mean[i]
            );
        }
    }
    // the last step adds no noise; others add sigma_t z
    let ancestral = SamplingMethod::Ancestral;
    assert_eq!(
        ddpm.reverse_step(ancestral, &[1.0], 0, None, &[0.0]).sigma,
        0.0
    );
    let sigma = ddpm
        .reverse_step(ancestral, &[1.0], 10, Some(9), &[0.0])
        .sigma;
    assert!((sigma - s.posterior_variance(10).sqrt()).abs() < 1e-12);
    let x = Ddpm::add_noise(&[1.0], sigma, &[2.0]);
    assert!((x[0] as f64 - (1.0 + 2.0 * sigma)).abs() < 1e-6);
}

#[test]
fn forward_marginal_statistics() {
    // x_t of a fixed x0 over many eps has mean sqrt(ab) x0 and variance 1 - ab
    use rand::{Rng, SeedableRng};
    let ddpm = Ddpm::new(NoiseSchedule::scene_diffuser(), ReverseVariance::Beta);
    let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let t = 60;
    let ab = ddpm.schedule().alpha_bar(t);
    let n = 20_000;
    let xs: Vec<f64> = (0..n)
        .map(|_| {
            let e: f32 = r.sample(rand_distr::StandardNormal);
            ddpm.q_sample(&[2.0], t, &[e])[0] as f64
        })
        .collect();
    let mean = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    assert!((mean - 2.0 * ab.sqrt()).abs() < 0.02, "{mean}");
    assert!((var - (1.0 - ab)).abs() < 0.02, "{var}");
    assert_eq!(ddpm.reverse_variance(t), ddpm.schedule().beta(t));
}

#[test]
fn ddim_timesteps_and_bad_settings() {
    let ddpm = Ddpm::new(NoiseSchedule::scene_diffuser(), ReverseVariance::Posterior);
    let ts = ddpm
        .timesteps(SamplingMethod::Ddim {
            steps: 10,
            eta: 0.0,
        })
        .unwrap();
    assert_eq!(ts, vec![99, 78, 60, 44, 31, 20, 11, 5, 1, 0]);
    assert_eq!(
        ddpm.timesteps(SamplingMethod::Ancestral).unwrap(),
        (0..100).rev().collect::<Vec<_>>()
    );
    for (steps, eta) in [(0, 0.0), (101, 0.0), (10, -0.1), (10, 1.5), (10, f64::NAN)] {
        let err = ddpm
            .timesteps(SamplingMethod::Ddim { steps, eta })
            .unwrap_err()
            .to_string();
        assert!(err.contains("DDIM"), "{err}");
    }
}

#[test]
fn quadratic_timesteps_are_distinct_and_span_the_chain() {
    for big_t in [1, 2, 7, 100, 1000] {
        for n in 1..=big_t.min(200) {
            let ts = quadratic_timesteps(big_t, n);
            assert_eq!(ts.len(), n, "T {big_t}, n {n}");
            assert_eq!(ts[0], big_t - 1, "T {big_t}, n {n}: {ts:?}");
            if n > 1 {
                assert_eq!(ts[n - 1], 0, "T {big_t}, n {n}");
            }
            assert!(
                ts.windows(2).all(|w| w[0] > w[1]),
                "T {big_t}, n {n}: {ts:?}"
            );
        }
        assert_eq!(
            quadratic_timesteps(big_t, big_t),
            (0..big_t).rev().collect::<Vec<_>>()
        );
    }
}

#[test]
fn ddim_with_eta_one_on_every_step_is_the_ancestral_step() {
    let ddpm = Ddpm::new(NoiseSchedule::scene_diffuser(), ReverseVariance::Posterior);
    let ddim = SamplingMethod::Ddim {
        steps: 100,
        eta: 1.0,
    };
    let xt = [0.7f32, -1.3, 0.2, 2.1];
    let eps = [-0.4f32, 0.9, 1.1, -0.05];
    for t in [1, 17, 50, 99] {
        let a = ddpm.reverse_step(SamplingMethod::Ancestral, &xt, t, Some(t - 1), &eps);
        let b = ddpm.reverse_step(ddim, &xt, t, Some(t - 1), &eps);
        assert!((a.sigma - b.sigma).abs() < 1e-12, "t = {t}");
        for (p, q) in a.mean.iter().zip(&b.mean) {
            assert!((p - q).abs() < 1e-5, "t = {t}: {p} vs {q}");
        }
    }
    // the last step lands on x0_hat with no noise
    let last = ddpm.reverse_step(ddim, &xt, 0, None, &eps);
    assert_eq!(last.sigma, 0.0);
    for (p, q) in last.mean.iter().zip(ddpm.predict_x0(&xt, 0, &eps)) {
        assert!((p - q).abs() < 1e-6);
    }
}

#[test]
fn deterministic_ddim_with_the_true_noise_walks_the_forward_marginals() {
    // x_t = q_sample(x0, t, eps) steps to exactly q_sample(x0, s, eps) when eps is the truth
    let ddpm = Ddpm::new(
        NoiseSchedule::new(100, BetaSchedule::Cosine { s: 0.008 }).unwrap(),
        ReverseVariance::Posterior,
    );
    let method = SamplingMethod::Ddim { steps: 7, eta: 0.0 };
    let x0 = [0.3f32, -0.8, 1.2];
    let eps = [1.0f32, 0.5, -1.5];
    let ts = ddpm.timesteps(method).unwrap();
    let mut x = ddpm.q_sample(&x0, ts[0], &eps);
    for (k, &t) in ts.iter().enumerate() {
        let next = ts.get(k + 1).copied();
        let step = ddpm.reverse_step(method, &x, t, next, &eps);
        assert_eq!(step.sigma, 0.0);
        x = step.mean;
        let want = match next {
            Some(s) => ddpm.q_sample(&x0, s, &eps),
            None => x0.to_vec(),
        };
        for (a, b) in x.iter().zip(&want) {
            assert!((a - b).abs() < 1e-4, "step {t} -> {next:?}: {a} vs {b}");
        }
    }
}

/// The clean estimate's clip commutes with rotations, keeps grasps inside the data's range
/// untouched, and applies only to a schedule that noises the data fully.
#[test]
fn the_clean_estimate_clip_is_equivariant_and_only_for_full_noise() {
    use model::sampler::{clip_clean_estimate, X0_TRANSLATION_BOUND};
    let rot = |m: &[[f64; 3]; 3], v: &[f32]| -> Vec<f32> {
        (0..3)
            .map(|i| (0..3).map(|k| m[i][k] * f64::from(v[k])).sum::<f64>() as f32)
            .collect()
    };
    let m = {
        let (c, s) = (0.6f64, 0.8f64);
        [
            [c, -s, 0.0],
            [s * 0.6, c * 0.6, -0.8],
            [s * 0.8, c * 0.8, 0.6],
        ]
    };
    let mut x: Vec<f32> = vec![
        9.0, -4.0, 2.0, 1.5, 0.2, -0.3, 0.1, 0.1, 0.05, 1.7, -0.2, -3.0,
    ];
    let mut turned: Vec<f32> = [rot(&m, &x[..3]), rot(&m, &x[3..6]), rot(&m, &x[6..9])].concat();
    turned.extend_from_slice(&x[9..]);
    clip_clean_estimate(&mut x);
    clip_clean_estimate(&mut turned);
    let want: Vec<f32> = [rot(&m, &x[..3]), rot(&m, &x[3..6]), rot(&m, &x[6..9])].concat();
    for (a, b) in want.iter().zip(&turned) {
        assert!((a - b).abs() < 1e-5, "{want:?} vs {turned:?}");
    }
    let n = |v: &[f32]| v.iter().map(|c| c * c).sum::<f32>().sqrt();
    assert!((n(&x[..3]) - X0_TRANSLATION_BOUND as f32).abs() < 1e-4);
    assert!((n(&x[3..6]) - 1.0).abs() < 1e-5);
    assert_eq!(
        &x[6..9],
        &[0.1, 0.1, 0.05],
        "a short column is left as it is"
    );
    assert_eq!(&x[9..], &[1.0, -0.2, -1.0]);
    let inside = vec![
        0.5f32, -1.0, 2.0, 0.6, 0.0, 0.8, 0.0, 1.0, 0.0, 0.3, -0.9, 1.0,
    ];
    let mut same = inside.clone();
    clip_clean_estimate(&mut same);
    assert_eq!(same, inside);
    let linear = NoiseSchedule::new(
        100,
        BetaSchedule::Linear {
            start: 1e-4,
            end: 1e-2,
        },
    )
    .unwrap();
    let cosine = NoiseSchedule::new(100, BetaSchedule::Cosine { s: 0.008 }).unwrap();
    assert!(!linear.noises_fully() && cosine.noises_fully());
}
