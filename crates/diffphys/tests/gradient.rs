//! The adjoint gradient of L_phys against central finite differences in f64 on real MultiDex meshes.

mod common;

use diffphys::{ObjectField, PhysConfig, PhysLoss};
use hand::{Grasp, HandModel};

fn exact_config() -> PhysConfig {
    let mut c = PhysConfig::default();
    c.stability.contact.leak = 0.0;
    c.stability.steps = 6;
    c
}

/// Checks every component: `|a_k − fd_k| <= tol · max(‖fd‖∞, 1)`, and returns the worst ratio.
fn check(field: &ObjectField, hand: &HandModel, config: PhysConfig, g: &Grasp, label: &str) {
    let loss = PhysLoss::new(field, hand, config).expect("loss");
    let x = g.to_vec();
    let e = loss.evaluate_one(0, &x, true).expect("eval");
    assert!(
        e.contacts > 0,
        "{label}: no contacts, the test would be vacuous"
    );
    assert!(e.stability > 0.0);
    if config.penetration_weight > 0.0 {
        assert!(
            e.penetration > 0.0,
            "{label}: no point inside the object, the L_pen part would be vacuous"
        );
    }
    let h = 1e-7;
    let mut fd = vec![0.0; x.len()];
    for k in 0..x.len() {
        let mut xp = x.clone();
        let mut xm = x.clone();
        xp[k] += h;
        xm[k] -= h;
        let lp = loss.evaluate_one(0, &xp, false).expect("eval+").loss;
        let lm = loss.evaluate_one(0, &xm, false).expect("eval-").loss;
        fd[k] = (lp - lm) / (2.0 * h);
    }
    let scale = fd.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let worst = e
        .grad
        .iter()
        .zip(&fd)
        .map(|(a, f)| (a - f).abs() / scale)
        .fold(0.0, f64::max);
    println!(
        "{label}: L {:.5} (stability {:.5}, pen {:.5}), contacts {}, candidates {}, |fd|inf {scale:.3}, worst rel {worst:.2e}",
        e.loss, e.stability, e.penetration, e.contacts, e.candidates
    );
    assert!(
        worst <= 1e-4,
        "{label}: gradient vs FD relative error {worst:.3e}\nadjoint {:?}\nfd {:?}",
        e.grad,
        fd
    );
}

#[test]
fn gradient_matches_finite_differences_on_multidex_alarm_clock() {
    let Some(data) = common::data("alarm_clock FD") else {
        return;
    };
    let field = common::object(&data, "alarm_clock", 48);
    let hand = common::hand(24);
    let g = common::multidex_alarm_clock(&data);
    // padding 4 mm so that the real grasp (0.2 mm from the surface) has several contacts
    let mut c = exact_config();
    c.padding = 4e-3;
    check(&field, &hand, c, &g, "alarm_clock");
    c.range_weight = 0.0;
    c.limit_weight = 0.0;
    check(&field, &hand, c, &g, "alarm_clock, L_stability alone");
}

#[test]
fn gradient_matches_finite_differences_on_gendexgrasp_apple() {
    let Some(data) = common::data("apple FD") else {
        return;
    };
    let field = common::object(&data, "apple", 48);
    let hand = common::hand(24);
    for (i, g) in common::apple_grasps(&data, 3).iter().enumerate() {
        check(
            &field,
            &hand,
            exact_config(),
            g,
            &format!("apple grasp {i}"),
        );
        // the refinement loss, and L_pen weighted so that its gradient dominates
        for a3 in [PhysConfig::REFINEMENT_PENETRATION_WEIGHT, 100.0] {
            let mut c = exact_config();
            c.penetration_weight = a3;
            check(&field, &hand, c, g, &format!("apple grasp {i}, a3 {a3}"));
        }
        let mut c = exact_config();
        c.range_weight = 0.0;
        c.limit_weight = 0.0;
        c.stability.steps = 12;
        check(
            &field,
            &hand,
            c,
            g,
            &format!("apple grasp {i}, L_stability alone, T 12"),
        );
    }
}
