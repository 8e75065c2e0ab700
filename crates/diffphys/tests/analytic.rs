//! Analytic properties: no contact keeps the velocity, a firm pinch damps it, the leaky gradient,
//! the corrected joint-limit hinge, thread-count independence and per-grasp errors.

mod common;

use diffphys::{
    ContactPoint, FieldOptions, JointLimitLoss, ObjectField, PhysConfig, PhysLoss, StabilityLoss,
};
use hand::{Grasp, JointLimits};

fn sphere_field() -> ObjectField {
    let mesh = geom::primitives::sphere_mesh(0.03, 48).expect("sphere");
    ObjectField::from_mesh(
        &mesh,
        &FieldOptions {
            resolution: 40,
            padding: 0.03,
        },
    )
    .expect("field")
}

/// Contact points at the given positions, with padding `delta`.
fn contacts(field: &ObjectField, positions: &[[f64; 3]], delta: f64) -> Vec<ContactPoint> {
    positions
        .iter()
        .map(|&p| {
            let s = field.sample(p).expect("inside the grid");
            let n = geom::vec3::normalize(s.gradient);
            ContactPoint {
                penetration: delta - s.distance,
                normal: n,
                lever: geom::vec3::sub(p, field.centre()),
            }
        })
        .collect()
}

/// A 3×3 pad of points around the surface point in direction `axis` (±1 along x), `depth` inside.
fn pad(sign: f64, depth: f64) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for i in -1..=1 {
        for j in -1..=1 {
            let (y, z) = (i as f64 * 0.004, j as f64 * 0.004);
            let x = sign * ((0.03f64 * 0.03 - y * y - z * z).sqrt() - depth);
            out.push([x, y, z]);
        }
    }
    out
}

#[test]
fn no_contact_keeps_the_initial_velocity() {
    let field = sphere_field();
    let st = StabilityLoss {
        speed: 0.5,
        ..StabilityLoss::default()
    };
    // points outside the padded surface by more than the free flight dt * T * speed
    let far = contacts(&field, &pad(1.0, -0.02), 0.0);
    let flight = st.speed * st.dt * st.steps as f64;
    assert!(far.iter().all(|p| p.penetration + flight < -0.005));
    let e = st.evaluate(&far, field.radius(), true);
    let expected = st.speed * st.speed;
    assert!(
        (e.loss - expected).abs() <= 1e-15,
        "L_stability {} != mean |v0|^2 = {expected}",
        e.loss
    );
    for ((v, w), v0) in e
        .final_velocities
        .iter()
        .zip(diffphys::initial_velocities(st.speed))
    {
        assert_eq!(*v, v0);
        assert_eq!(*w, [0.0; 3]);
    }
    assert!(e
        .grads
        .iter()
        .all(|g| g.penetration == 0.0 && g.normal == [0.0; 3] && g.lever == [0.0; 3]));
}

#[test]
fn hand_far_from_the_object_gives_mean_squared_speed() {
    let field = sphere_field();
    let hand = common::hand(16);
    let loss = PhysLoss::new(&field, &hand, PhysConfig::default()).expect("loss");
    let mut g = Grasp::from_slice(&[0.0; 33], 24).expect("grasp");
    g.translation = [1.0, 1.0, 1.0];
    g.rot6d = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let e = &loss.loss_and_grad(&[g])[0].as_ref().expect("eval").clone();
    let s = loss.config().stability.speed;
    assert_eq!(e.candidates, 0);
    assert!((e.stability - s * s).abs() <= 1e-15);
}

#[test]
fn firm_pinch_damps_every_direction() {
    let field = sphere_field();
    let st = StabilityLoss::default();
    let delta = 0.0;
    let mut both = pad(1.0, 0.002);
    both.extend(pad(-1.0, 0.002));
    let pinch = contacts(&field, &both, delta);
    assert!(pinch.iter().all(|p| p.penetration > 0.0015));
    let e = st.evaluate(&pinch, field.radius(), false);
    let free = st.speed * st.speed;
    println!(
        "pinch: L {:.4} (free {free}), finals {:?}",
        e.loss, e.final_velocities
    );
    // along the pinch axis the springs stop it, across it friction from the squeeze does
    for (v, _) in &e.final_velocities {
        assert!(geom::vec3::norm(*v) < 0.3 * st.speed, "final speed {v:?}");
    }
    assert!(e.loss < 0.05 * free);
    // one finger alone holds nothing when pushed away from it
    let one = contacts(&field, &pad(1.0, 0.002), delta);
    let e1 = st.evaluate(&one, field.radius(), false);
    println!("one finger: L {:.4}", e1.loss);
    assert!(e1.loss > 5.0 * e.loss);
    assert!(e1.final_velocities[1].0[0] < -0.9 * st.speed);
}

#[test]
fn leaky_gradient_only_when_enabled_and_only_out_of_contact() {
    let field = sphere_field();
    let st = StabilityLoss {
        speed: 0.5,
        ..StabilityLoss::default()
    };
    // outside the surface by more than the free flight: never in contact
    let near = contacts(&field, &pad(1.0, -0.015), 0.0);
    let flight = st.speed * st.dt * st.steps as f64;
    assert!(near.iter().all(|p| p.penetration + flight < 0.0));
    let exact = StabilityLoss {
        contact: diffphys::ContactModel {
            leak: 0.0,
            ..st.contact
        },
        ..st
    };
    let e0 = exact.evaluate(&near, field.radius(), true);
    let e1 = st.evaluate(&near, field.radius(), true);
    assert_eq!(e0.loss, e1.loss);
    assert!(e0.grads.iter().all(|g| g.penetration_leak == 0.0));
    // pushing +x moves the object away from these points; -x into them: more contact helps, so the
    // leak is negative (increase penetration) for every point
    assert!(e1.grads.iter().all(|g| g.penetration_leak < 0.0));
    assert!(e1.grads.iter().all(|g| g.penetration == 0.0));
}

#[test]
fn joint_limit_loss_is_the_corrected_hinge() {
    let limits = JointLimits {
        lower: vec![-0.5, 0.0],
        upper: vec![0.5, 1.0],
    };
    let l = JointLimitLoss::new(limits);
    let mut g = vec![0.0; 2];
    // inside: zero (the paper's printed max(q - q_low, 0) would give 0.3 + 0.7 here)
    assert_eq!(l.evaluate(&[-0.2, 0.7], &mut g), 0.0);
    assert_eq!(g, vec![0.0, 0.0]);
    let v = l.evaluate(&[-0.8, 1.25], &mut g);
    assert!((v - (0.3 + 0.25)).abs() < 1e-15);
    assert_eq!(g, vec![-1.0, 1.0]);
}

#[test]
fn results_do_not_depend_on_thread_count_and_nan_grasps_get_their_own_error() {
    let Some(data) = common::data("thread independence") else {
        return;
    };
    let field = common::object(&data, "apple", 32);
    let hand = common::hand(16);
    let loss = PhysLoss::new(&field, &hand, PhysConfig::default()).expect("loss");
    let mut grasps = common::apple_grasps(&data, 8);
    grasps[3].joints[5] = f64::NAN;
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| loss.loss_and_grad(&grasps))
    };
    let (a, b) = (run(1), run(2));
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        if i == 3 {
            let msg = x.as_ref().expect_err("NaN grasp rejected").to_string();
            assert!(msg.contains("grasp 3") && msg.contains("value 14"), "{msg}");
        } else {
            assert_eq!(x.as_ref().expect("ok"), y.as_ref().expect("ok"));
        }
    }
    let bad = loss.loss_and_grad_flat(&[0.0; 34]);
    assert!(bad.expect_err("length").to_string().contains("grasp batch"));
}
