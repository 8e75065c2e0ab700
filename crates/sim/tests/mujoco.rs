//! The protocol's facts on the MuJoCo engine (feature `mujoco`): the free-object calibration, the
//! hand where the grasp puts it, the held pinch and the pinch moved away. GenDexGrasp's apple
//! grasps, grasps 30 cm away (`engines.rs`) and the frame invariance (`frame_invariance.rs`) run
//! on every engine of the build.

#![cfg(feature = "mujoco")]

mod common;

use hand::HandModel;
use sim::mujoco::MjScene;
use sim::physics::{Engine, ObjectStep, Physics};
use sim::protocol::{Load, Protocol};
use sim::trial::{push_test, Pushes};
use sim::Evaluator;

#[test]
fn mujoco_isaac_free_object_moves_3_8_to_4_5_cm_in_60_steps() {
    let params = Protocol::Isaac.params(60);
    let object = common::box_object();
    let mut scene = MjScene::object_only(&params, &object).unwrap();
    let volume = 0.05 * 0.06 * 0.07;
    let mass = scene.object_mass();
    assert!(
        (mass - 10_000.0 * volume).abs() < 1e-3 * 10_000.0 * volume,
        "{mass} kg"
    );
    let outcome = push_test(&params, &object, &mut scene, Pushes::All);
    let d = outcome.displacement_m[object.frame().loads()[0].0];
    let expected = common::physx_free_motion(0.5, 10.0, 1.0 / 60.0, 60);
    assert!((0.038..=0.045).contains(&d), "{d} m");
    assert!((d - expected).abs() < 2e-4, "{d} m vs {expected} m");
    assert!(!outcome.success);
    for (k, d) in outcome.displacement_m.iter().enumerate() {
        assert!(*d > 0.02 && *d < 0.045, "direction {k}: {d} m");
        assert!(
            outcome.rotation_deg[k] < 1e-6,
            "a load at the centre of mass turns nothing"
        );
    }
}

#[test]
fn mujoco_strict_free_object_falls_half_a_t_squared() {
    let params = Protocol::Strict.params(60);
    let Load::Acceleration(a) = params.load else {
        panic!("strict loads by acceleration");
    };
    let object = common::box_object();
    let mut scene = MjScene::object_only(&params, &object).unwrap();
    let outcome = push_test(&params, &object, &mut scene, Pushes::All);
    let expected = 0.5 * a;
    for d in outcome.displacement_m {
        assert!((d - expected).abs() < 1e-3 * expected, "{d} vs {expected}");
    }
    // and without the reset an explicit step keeps the velocity it gained
    let mut scene = MjScene::object_only(&params, &object).unwrap();
    let start = scene.object_pose();
    scene.step(ObjectStep::Leapfrog {
        acceleration: [a, 0.0, 0.0],
    });
    let (d, _) = MjScene::motion(&start, &scene.object_pose());
    assert!((d - a / 7200.0).abs() < 1e-9, "{d}");
}

#[test]
fn mujoco_scene_places_the_hand_at_the_grasp() {
    let hand = HandModel::shadowhand().unwrap();
    let (grasp, object) = common::pinch(&hand, common::GAP);
    let params = Protocol::Isaac.params(60);
    let rig = sim::rig::HandRig::new(&hand).unwrap();
    let in_scene = object.frame().grasp(&grasp, hand.decoding());
    let world = sim::mjcf::GraspWorld {
        params: &params,
        object: &object,
        hand: &hand,
        rig: &rig,
        grasp: &in_scene,
        targets: in_scene.joints(),
    };
    let scene = MjScene::with_hand(&world).unwrap();
    let mjcf = sim::mjcf::grasp_scene(&world, sim::mjcf::Actuation::Torque, "pinch").unwrap();
    let q = scene.joint_coordinates();
    assert_eq!(q.len(), mjcf.joints.len());
    for (j, v) in mjcf.joints.iter().zip(&q) {
        assert!((v - in_scene.joints()[j.dof]).abs() < 1e-12, "{}", j.name);
    }
    // 22 finger joints: the wrist is held
    assert_eq!(q.len(), hand.dof() - 2);
}

#[test]
fn mujoco_pinch_passes_isaac_and_fails_2_cm_away() {
    let hand = HandModel::shadowhand().unwrap();
    let (grasp, object) = common::pinch(&hand, common::GAP);
    let ev = Evaluator::new(Protocol::Isaac, 60, hand)
        .unwrap()
        .on(Engine::Mujoco)
        .unwrap();
    let mut held = 0;
    for k in 0..8 {
        let g = ev.validate(0, &common::jittered(&grasp, k)).unwrap();
        held += ev.run(&object, &g).unwrap().push.success as usize;
    }
    assert!(held >= 5, "{held} of 8 held");
    let mut away = grasp.clone();
    away[2] += 0.02;
    let g = ev.validate(0, &away).unwrap();
    assert!(!ev.run(&object, &g).unwrap().push.success);
}
