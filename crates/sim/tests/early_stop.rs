//! The early stop: the test ends at the first direction that fails, with the same verdict and the same
//! numbers for the directions run as the full six, and `null` for the others in the JSON report.

mod common;

use hand::HandModel;
use sim::contact::{SurfaceContact, CONTACT_DISTANCE};
use sim::protocol::{Protocol, ProtocolParams};
use sim::scene::Scene;
use sim::squeeze::squeeze_targets;
use sim::trial::{push_test, settle, PushOutcome, Pushes};
use sim::{Evaluator, GraspReport};

/// The evaluator's pipeline by hand, with every direction run.
fn all_six(ev: &Evaluator, object: &sim::ObjectModel, grasp: &[f64]) -> PushOutcome {
    let params: &ProtocolParams = ev.params();
    let hand = ev.hand();
    let grasp = &object
        .frame()
        .grasp(&ev.validate(0, grasp).unwrap(), hand.decoding());
    let contact = SurfaceContact::measure(hand, object, grasp, CONTACT_DISTANCE).unwrap();
    let targets = squeeze_targets(&params.squeeze, hand, grasp, &contact).unwrap();
    let rig = sim::rig::HandRig::new(hand).unwrap();
    let mut scene = Scene::with_hand(params, object, hand, &rig, grasp, &targets).unwrap();
    settle(params, &mut scene);
    push_test(params, object, &mut scene, Pushes::All)
}

/// Runs `grasp` both ways and checks that the early stop changes nothing but the skipped directions.
fn check(ev: &Evaluator, object: &sim::ObjectModel, grasp: &[f64]) -> GraspReport {
    let g = ev.validate(0, grasp).unwrap();
    let full = all_six(ev, object, &g);
    let report = ev.evaluate_one(object, 0, grasp);
    assert!(report.error.is_none(), "{:?}", report.error);
    assert_eq!(report.success, full.success);
    assert_eq!(full.pushes_run, 6);
    // the directions in the order the test runs them
    let order: Vec<usize> = object.frame().loads().iter().map(|&(k, _)| k).collect();
    let first_failure = (0..6).find(|&n| {
        let k = order[n];
        full.displacement_m[k] >= ev.params().max_displacement
            || ev
                .params()
                .max_rotation_deg
                .is_some_and(|r| full.rotation_deg[k] >= r)
    });
    let run = first_failure.map_or(6, |n| n + 1);
    assert_eq!(report.pushes_run, run, "{full:?}");
    for (n, &k) in order.iter().enumerate() {
        if n < run {
            assert_eq!(
                report.displacement_m[k], full.displacement_m[k],
                "direction {k}"
            );
            assert_eq!(
                report.rotation_deg[k], full.rotation_deg[k],
                "direction {k}"
            );
        } else {
            assert!(report.displacement_m[k].is_nan() && report.rotation_deg[k].is_nan());
        }
    }
    report
}

#[test]
fn a_passing_pinch_runs_all_six_directions() {
    let hand = HandModel::shadowhand().unwrap();
    let (grasp, object) = common::pinch(&hand, common::GAP);
    let ev = Evaluator::new(Protocol::Isaac, 60, hand).unwrap();
    let passing = (0..8)
        .map(|k| check(&ev, &object, &common::jittered(&grasp, k)))
        .find(|r| r.success)
        .expect("a held pinch among the eight shifts");
    assert_eq!(passing.pushes_run, 6);
}

#[test]
fn a_failing_pinch_stops_at_its_first_failed_direction() {
    let hand = HandModel::shadowhand().unwrap();
    let (grasp, object) = common::pinch(&hand, common::GAP);
    let mut params = Protocol::Strict.params(60);
    params.friction = 0.0;
    let ev = Evaluator::with_params(params, hand).unwrap();
    let r = check(&ev, &object, &grasp);
    assert!(!r.success && r.pushes_run < 6, "{r:?}");
    // skipped directions are null in the JSON, and read back as NaN
    let json: serde_json::Value = serde_json::to_value(&r).unwrap();
    let shown = json["displacement_m"].as_array().unwrap();
    assert_eq!(shown.len(), 6);
    assert_eq!(shown.iter().filter(|v| v.is_f64()).count(), r.pushes_run);
    assert_eq!(
        shown.iter().filter(|v| v.is_null()).count(),
        6 - r.pushes_run
    );
    assert_eq!(json["pushes_run"], r.pushes_run);
    let back: GraspReport = serde_json::from_value(json).unwrap();
    assert_eq!(back.pushes_run, r.pushes_run);
    for (a, b) in back.displacement_m.iter().zip(&r.displacement_m) {
        assert!(a == b || (a.is_nan() && b.is_nan()), "{a} vs {b}");
    }
}
