//! Analytic cases: a box pinched between thumb and index passes `isaac`; moved 2 cm away it fails;
//! without friction it fails `strict`.

mod common;

use hand::HandModel;
use sim::protocol::Protocol;
use sim::Evaluator;

#[test]
fn scene_places_the_hand_where_forward_kinematics_does() {
    let hand = HandModel::shadowhand().unwrap();
    let (grasp, object) = common::pinch(&hand, common::GAP);
    let params = Protocol::Isaac.params(60);
    let rig = sim::rig::HandRig::new(&hand).unwrap();
    let in_scene = object.frame().grasp(&grasp, hand.decoding());
    let grasp = in_scene.as_slice();
    let scene = sim::scene::Scene::with_hand(&params, &object, &hand, &rig, &in_scene, &grasp[9..])
        .unwrap();
    let fk = hand.link_poses(grasp).unwrap();
    let poses = scene.hand_poses();
    assert_eq!(poses.len(), rig.links.len());
    for (link, pose) in rig.links.iter().zip(&poses) {
        let want = fk[link.hand_link].translation;
        let got = pose.translation;
        let err = ((got.x as f64 - want[0]).powi(2)
            + (got.y as f64 - want[1]).powi(2)
            + (got.z as f64 - want[2]).powi(2))
        .sqrt();
        assert!(err < 1e-5, "link {}: {err} m", link.hand_link);
    }
    // the fingers' multibodies and the held wrist report the grasp's joint coordinates
    let coords = scene.joint_coordinates();
    assert_eq!(coords.len(), rig.links.len() - 1);
    for (joint, c) in rig.joints().zip(&coords) {
        let want = grasp[9 + joint.dof];
        assert!((c - want).abs() < 1e-5, "{}: {c} vs {want}", joint.name);
    }
}

#[test]
fn pinch_passes_isaac() {
    let hand = HandModel::shadowhand().unwrap();
    let (grasp, object) = common::pinch(&hand, common::GAP);
    let ev = Evaluator::new(Protocol::Isaac, 60, hand).unwrap();
    let mut held = 0;
    for k in 0..8 {
        let g = ev.validate(0, &common::jittered(&grasp, k)).unwrap();
        let out = ev.run(&object, &g).unwrap();
        println!("{k}: {:?}", out.push);
        assert_eq!(out.penetration_mm, 0.0);
        assert!(out.contacts >= 2, "{}", out.contacts);
        if out.push.success {
            assert!(out.push.displacement_m.iter().all(|&d| d < 0.01));
            held += 1;
        }
    }
    // a marginal grasp (see common::BOX_SIDE): most of the eight hold
    assert!(held >= 5, "{held} of 8 held");
}

#[test]
fn pinch_moved_2_cm_away_fails_isaac() {
    let hand = HandModel::shadowhand().unwrap();
    let (mut grasp, object) = common::pinch(&hand, common::GAP);
    grasp[2] += 0.02 + 2.0 * common::BOX_SIDE;
    let ev = Evaluator::new(Protocol::Isaac, 60, hand).unwrap();
    let g = ev.validate(0, &grasp).unwrap();
    let out = ev.run(&object, &g).unwrap();
    println!("{:?} contacts {}", out.push, out.contacts);
    assert!(!out.push.success);
    assert!(
        out.push.displacement_m.iter().any(|&d| d > 0.03),
        "{:?}",
        out.push.displacement_m
    );
}

#[test]
fn frictionless_pinch_fails_strict() {
    let hand = HandModel::shadowhand().unwrap();
    let (grasp, object) = common::pinch(&hand, common::GAP);
    let mut params = Protocol::Strict.params(60);
    params.friction = 0.0;
    let ev = Evaluator::with_params(params, hand).unwrap();
    let out = ev.run(&object, &ev.validate(0, &grasp).unwrap()).unwrap();
    assert!(!out.push.success, "{:?}", out.push);
    // without friction nothing resists a load across the pinch axis: at least one direction runs free
    assert!(
        out.push.displacement_m.iter().any(|&d| d > 1.0),
        "{:?}",
        out.push.displacement_m
    );
}
