//! The fitted latent prior: it recovers a known aggregate posterior, its draws have the fitted
//! moments, bad fits are refused, and an FFHNet-like model fitted with one carries it through a
//! checkpoint and samples from it.

mod common;

use baselines::checkpoint::{self, CONFIG_FILE, DIR};
use baselines::{Baseline, BaselineConfig, FfhnetConfig, GraspGenerator, LatentPrior};
use model::progress::Silent;
use model::TrainConfig;
use rand::Rng;

/// `L L^T` of a prior.
fn covariance(p: &LatentPrior) -> Vec<Vec<f64>> {
    let d = p.dim();
    (0..d)
        .map(|i| {
            (0..d)
                .map(|j| {
                    (0..d)
                        .map(|k| p.scale_tril[i][k] * p.scale_tril[j][k])
                        .sum()
                })
                .collect()
        })
        .collect()
}

/// Means drawn from `N(m, A A^T)` with per-point variances `v`: the fit returns
/// `m` and `A A^T + diag(v)` to sampling tolerance.
#[test]
fn fit_recovers_the_aggregate_posterior() {
    let mut rng = common::rng(11);
    let m = [0.5, -2.0, 1.0];
    let a = [[3.0, 0.0, 0.0], [1.0, 2.0, 0.0], [-0.5, 0.5, 1.0]];
    let v = [0.04, 0.09, 0.01];
    let n = 40_000;
    let means: Vec<Vec<f64>> = (0..n)
        .map(|_| {
            let e: Vec<f64> = (0..3)
                .map(|_| rng.sample(rand_distr::StandardNormal))
                .collect();
            (0..3)
                .map(|i| m[i] + (0..3).map(|k| a[i][k] * e[k]).sum::<f64>())
                .collect()
        })
        .collect();
    let variances = vec![v.to_vec(); n];
    let p = LatentPrior::fit(&means, &variances).unwrap();
    for (got, want) in p.mean.iter().zip(m) {
        assert!((got - want).abs() < 0.05, "mean {:?}", p.mean);
    }
    let c = covariance(&p);
    for i in 0..3 {
        for j in 0..3 {
            let want =
                (0..3).map(|k| a[i][k] * a[j][k]).sum::<f64>() + if i == j { v[i] } else { 0.0 };
            assert!(
                (c[i][j] - want).abs() < 0.05 * want.abs().max(1.0),
                "C[{i}][{j}] = {}, want {want}",
                c[i][j]
            );
        }
        for j in i + 1..3 {
            assert_eq!(p.scale_tril[i][j], 0.0, "L is lower triangular");
        }
    }
    // draws have the fitted moments
    let draws: Vec<Vec<f64>> = (0..n).map(|_| p.sample(&mut rng)).collect();
    let refit = LatentPrior::fit(&draws, &vec![vec![0.0; 3]; n]).unwrap();
    for (x, y) in refit.mean.iter().zip(&p.mean) {
        assert!((x - y).abs() < 0.05, "{:?} vs {:?}", refit.mean, p.mean);
    }
    for (x, y) in covariance(&refit).iter().flatten().zip(c.iter().flatten()) {
        assert!((x - y).abs() < 0.05 * y.abs().max(1.0), "{x} vs {y}");
    }
}

#[test]
fn bad_fits_are_refused() {
    let ok = vec![vec![0.0, 1.0], vec![1.0, 0.0]];
    let var = vec![vec![0.1, 0.1]; 2];
    assert!(LatentPrior::fit(&ok, &var).is_ok());
    let err = |means: &[Vec<f64>], vars: &[Vec<f64>]| {
        LatentPrior::fit(means, vars).err().unwrap().to_string()
    };
    assert!(err(&ok[..1], &var[..1]).contains("at least 2 rows"));
    assert!(err(&ok, &var[..1]).contains("1 variances"));
    assert!(err(&[vec![0.0, f64::NAN], vec![1.0, 0.0]], &var).contains("finite"));
    assert!(err(&[vec![0.0, 1.0], vec![1.0]], &var).contains("expected 2"));
    // identical means and zero variances: a singular covariance
    let same = vec![vec![1.0, 1.0]; 3];
    assert!(err(&same, &vec![vec![0.0, 0.0]; 3]).contains("not positive definite"));
}

/// Training leaves the prior at `N(0, I)`; a fitted prior saved with the checkpoint comes back;
/// the reloaded model samples bit for bit like the fitted one and differs from sampling
/// `N(0, I)`; a prior of the wrong dimension in the config is refused by name.
#[test]
fn fitted_cvae_keeps_its_prior_through_a_checkpoint() {
    let out = common::tmp("latent-prior");
    let data = common::dataset(7, 2, 4, 128);
    let mut cfg = TrainConfig::new(2, 3);
    cfg.objects_per_batch = 2;
    cfg.grasps_per_object = 2;
    let arch = BaselineConfig::Ffhnet(FfhnetConfig::tiny(128));
    let objects = data.objects.clone();
    let (_, model) =
        baselines::train(data, "ffh", &arch, cfg, &common::hand(), &out, &mut Silent).unwrap();
    assert_eq!(model.latent_prior(), None);
    let Baseline::Ffhnet(mut model) = model else {
        panic!("an FFHNet-like model")
    };
    model.fit_latent_prior(&objects, 0).unwrap();
    let prior = model.latent_prior().expect("a fitted prior").clone();
    assert_eq!(prior.dim(), FfhnetConfig::tiny(128).latent);
    let (_, mut meta) = checkpoint::read_meta(&out).unwrap();
    meta.latent_prior = Some(prior.clone());
    let weights: Vec<_> = model
        .params()
        .iter()
        .map(|(n, v)| (n.clone(), v.as_tensor().clone()))
        .collect();
    checkpoint::save(&out, &meta, &weights).unwrap();
    let names = common::joint_names();
    let loaded = checkpoint::load(&out, &names).unwrap();
    assert_eq!(loaded.latent_prior(), Some(&prior));
    let cloud = common::cloud(&mut common::rng(3), 128, [0.0, 0.0, 0.01]);
    let fitted = loaded.sample(&cloud, 4, 5).unwrap();
    assert_eq!(model.sample(&cloud, 4, 5).unwrap(), fitted);

    let cfg_path = out.join(DIR).join(CONFIG_FILE);
    let config = std::fs::read_to_string(&cfg_path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&config).unwrap();
    v.as_object_mut().unwrap().remove("latent_prior");
    std::fs::write(&cfg_path, v.to_string()).unwrap();
    let standard = checkpoint::load(&out, &names).unwrap();
    assert_eq!(standard.latent_prior(), None);
    assert_ne!(standard.sample(&cloud, 4, 5).unwrap(), fitted);

    v["latent_prior"] = serde_json::json!({"mean": [0.0], "scale_tril": [[1.0]]});
    std::fs::write(&cfg_path, v.to_string()).unwrap();
    let err = checkpoint::load(&out, &names).err().unwrap().to_string();
    assert!(
        err.contains("config.json") && err.contains("latent prior"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(out);
}
