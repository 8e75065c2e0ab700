//! The clean-grasp loss: its cotangent against finite differences (f64), what it penalises, and
//! the trainer that adds it.

mod common;

use common::{hand, normaliser, rng, rotation, tiny_dataset, tiny_train_config};
use model::checkpoint::{Checkpoint, MODEL_FILE};
use model::clean_loss::{CleanGraspLoss, CleanLossConfig, CleanLossInput};
use model::progress::Silent;
use model::{Ddpm, DiffusionConfig, GraspDataset, ModelConfig, TrainConfig, Trainer};
use rand::Rng;

fn box_mesh() -> geom::Mesh {
    geom::primitives::box_mesh([0.06, 0.08, 0.1]).unwrap()
}

fn ddpm() -> Ddpm {
    DiffusionConfig::default().ddpm().unwrap()
}

/// Normalised grasps about the origin: the root at `centre` with a random rotation and joints.
fn normalised_grasps(seed: u64, n: usize, centre: [f64; 3]) -> Vec<f64> {
    let mut r = rng(seed);
    let norm = normaliser(0.03);
    let mut out = Vec::new();
    for _ in 0..n {
        let mut g = common::grasp(&mut r, centre);
        g[..3].copy_from_slice(&centre);
        g[3..9].copy_from_slice(&hand::matrix_to_rot6d(&rotation(&mut r)));
        out.extend(
            norm.normalise(&g, [0.0; 3])
                .unwrap()
                .into_iter()
                .map(f64::from),
        );
    }
    out
}

#[test]
fn the_cotangent_is_the_gradient_of_the_loss() {
    let h = hand();
    let loss = CleanGraspLoss::new(CleanLossConfig::new(0.5), &h, &[box_mesh()]).unwrap();
    let (norm, ddpm) = (normaliser(0.03), ddpm());
    let d = 9 + h.dof();
    let mut r = rng(7);
    let n = 4;
    let xt = normalised_grasps(3, n, [0.0, 0.0, 0.04]);
    let t: Vec<usize> = (0..n).map(|_| r.random_range(0..100)).collect();
    let eps: Vec<f64> = (0..n * d)
        .map(|_| 0.05 * r.random_range(-1.0..1.0))
        .collect();
    let value = |eps: &[f64]| {
        let input = CleanLossInput {
            object: 0,
            centroid: [0.0; 3],
            xt: &xt,
            t: &t,
            eps,
            batch_grasps: 8,
        };
        loss.terms(&input, &norm, &ddpm).unwrap()
    };
    let at = value(&eps);
    assert_eq!(at.evaluated, n);
    assert!(at.loss > 0.0 && at.penetration_sum > 0.0, "{at:?}");
    // directional derivatives along random directions: the energy is piecewise smooth (trilinear
    // SDF cells, hinge terms), so a small step stays on one piece
    for k in 0..6 {
        let v: Vec<f64> = (0..n * d).map(|_| r.random_range(-1.0..1.0)).collect();
        let h = 1e-6;
        let shifted = |s: f64| -> Vec<f64> { eps.iter().zip(&v).map(|(e, v)| e + s * v).collect() };
        let fd = (value(&shifted(h)).loss - value(&shifted(-h)).loss) / (2.0 * h);
        let analytic: f64 = at.cotangent.iter().zip(&v).map(|(c, v)| c * v).sum();
        assert!(
            (fd - analytic).abs() <= 1e-4 * (1.0 + fd.abs()),
            "direction {k}: finite difference {fd}, cotangent {analytic}"
        );
    }
}

#[test]
fn a_hand_inside_the_object_is_penalised_and_one_far_away_is_not_inside() {
    let h = hand();
    let loss = CleanGraspLoss::new(CleanLossConfig::new(1.0), &h, &[box_mesh()]).unwrap();
    let (norm, ddpm) = (normaliser(0.03), ddpm());
    let d = 9 + h.dof();
    let terms = |centre: [f64; 3]| {
        let xt = normalised_grasps(5, 3, centre);
        // t = 0 and eps = 0: x0_hat is x_t itself
        let eps = vec![0.0; xt.len()];
        let input = CleanLossInput {
            object: 0,
            centroid: [0.0; 3],
            xt: &xt,
            t: &[0, 0, 0],
            eps: &eps,
            batch_grasps: 3,
        };
        assert_eq!(xt.len(), 3 * d);
        loss.terms(&input, &norm, &ddpm).unwrap()
    };
    let inside = terms([0.0, 0.0, 0.0]);
    let far = terms([0.3, 0.0, 0.0]);
    assert!(inside.penetration_sum / 3.0 > 0.01, "{inside:?}");
    assert_eq!(far.penetration_sum, 0.0, "{far:?}");
    assert!(
        inside.loss > 0.0 && far.loss > 0.0,
        "the pads are pulled to the surface"
    );
    let wrong = CleanLossInput {
        object: 1,
        centroid: [0.0; 3],
        xt: &[],
        t: &[],
        eps: &[],
        batch_grasps: 1,
    };
    assert!(loss.terms(&wrong, &norm, &ddpm).is_err(), "object 1 of 1");
    assert!(CleanGraspLoss::new(CleanLossConfig::new(0.0), &h, &[box_mesh()]).is_err());
    assert!(CleanGraspLoss::new(CleanLossConfig::new(f64::NAN), &h, &[box_mesh()]).is_err());
}

fn dataset() -> GraspDataset {
    tiny_dataset(2, 5)
}

fn config(steps: usize) -> TrainConfig {
    TrainConfig {
        clean_loss: Some(CleanLossConfig::new(0.01)),
        ..tiny_train_config(steps)
    }
}

fn surfaces() -> CleanGraspLoss {
    CleanGraspLoss::new(
        CleanLossConfig::new(0.01),
        &hand(),
        &[box_mesh(), box_mesh()],
    )
    .unwrap()
}

#[test]
fn the_trainer_adds_the_loss_reports_it_and_resumes_exactly() {
    let cfg = ModelConfig::tiny(64);
    let dir = std::env::temp_dir().join(format!("model-clean-loss-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);

    // asked for but not given, given but not asked for, given for the wrong objects: refused
    let mut t = Trainer::new(&cfg, config(4), dataset(), hand()).unwrap();
    assert!(t.train_step().is_err());
    let mut plain = config(4);
    plain.clean_loss = None;
    let mut p = Trainer::new(&cfg, plain, dataset(), hand()).unwrap();
    assert!(p.set_clean_loss(surfaces()).is_err());
    let one = CleanGraspLoss::new(CleanLossConfig::new(0.01), &hand(), &[box_mesh()]).unwrap();
    assert!(t.set_clean_loss(one).is_err());

    // the loss changes the update, not the reported epsilon loss of the first step
    t.set_clean_loss(surfaces()).unwrap();
    let with = t.train_step().unwrap();
    let without = p.train_step().unwrap();
    assert_eq!(with.loss, without.loss, "same batch, same first parameters");
    assert_ne!(with.grad_norm, without.grad_norm);
    let clean = with.clean.expect("the clean loss's figures");
    assert!(clean.loss > 0.0 && clean.energy.is_finite() && clean.penetration >= 0.0);
    assert!(without.clean.is_none());

    // an uninterrupted run and one resumed from its checkpoint after 2 updates agree bitwise
    let mut full = Trainer::new(&cfg, config(4), dataset(), hand()).unwrap();
    full.set_clean_loss(surfaces()).unwrap();
    let full_losses = full.run(&dir.join("full"), &mut Silent).unwrap().losses;
    let mut first = Trainer::new(&cfg, config(4), dataset(), hand()).unwrap();
    first.set_clean_loss(surfaces()).unwrap();
    let mut losses = vec![
        first.train_step().unwrap().loss,
        first.train_step().unwrap().loss,
    ];
    first.save(&dir.join("cut")).unwrap();
    let ckpt = Checkpoint::open(&dir.join("cut")).unwrap();
    assert_eq!(ckpt.meta.train.clean_loss, Some(CleanLossConfig::new(0.01)));
    let mut resumed = Trainer::resume(&ckpt, dataset(), hand(), None).unwrap();
    resumed.set_clean_loss(surfaces()).unwrap();
    losses.extend(resumed.run(&dir.join("cut"), &mut Silent).unwrap().losses);
    assert_eq!(losses, full_losses);
    let a = Checkpoint::open(&dir.join("full"))
        .unwrap()
        .tensors(MODEL_FILE)
        .unwrap();
    let b = Checkpoint::open(&dir.join("cut"))
        .unwrap()
        .tensors(MODEL_FILE)
        .unwrap();
    for (k, x) in &a {
        let x = x.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let y = b[k].flatten_all().unwrap().to_vec1::<f32>().unwrap();
        assert_eq!(x, y, "{k}");
    }
    let csv = std::fs::read_to_string(dir.join("cut/metrics.csv")).unwrap();
    let last = csv.lines().last().unwrap();
    assert_eq!(last.split(',').count(), 8, "{last}");
    assert!(last.split(',').all(|f| !f.is_empty()), "{last}");
    let _ = std::fs::remove_dir_all(&dir);
}
