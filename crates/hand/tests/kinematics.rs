//! Forward kinematics against ../shared/data/reference/fk_reference.json, the built-in ShadowHand
//! against the URDF, and the real MultiDex grasp touching its object.

mod common;

use common::{fk_reference, shared, vec_of};
use geom::vec3::{norm, sub};
use hand::{rot6d_to_matrix, HandModel, HandOptions, Rot6dDecoding, Shape};

fn close(a: [f64; 3], b: &[f64], tol: f64, what: &str) {
    let d = norm(sub(a, [b[0], b[1], b[2]]));
    assert!(d <= tol, "{what}: {a:?} vs {b:?} ({d:.3e} m)");
}

fn check_origins(
    hand: &HandModel,
    q33: &[f64],
    expected: &serde_json::Map<String, serde_json::Value>,
    what: &str,
) {
    let poses = hand.link_poses(q33).unwrap();
    for (link, v) in expected {
        let l = hand
            .link_index(link)
            .unwrap_or_else(|| panic!("no link {link}"));
        close(
            poses[l].translation,
            &vec_of(v),
            1e-6,
            &format!("{what} {link}"),
        );
    }
}

fn grasp_with_joints(hand: &HandModel, q: &[f64]) -> Vec<f64> {
    let mut g = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    g.extend_from_slice(q);
    assert_eq!(g.len(), hand.grasp_dim());
    g
}

#[test]
fn builtin_zero_pose_matches_documented_values_without_shared() {
    let hand = HandModel::shadowhand().unwrap();
    assert_eq!(hand.dof(), 24);
    assert_eq!(hand.tree().links().len(), 30);
    assert_eq!(hand.surface().points.len(), 25 * 64);
    let names = hand.joint_names();
    assert_eq!(names[..3], ["WRJ2", "WRJ1", "FFJ4"]);
    assert_eq!(names[23], "THJ1");
    let poses = hand
        .link_poses(&grasp_with_joints(&hand, &[0.0; 24]))
        .unwrap();
    // MULTIDEX_FORMAT.md section 5
    for (link, want) in [
        ("palm", [0.0, -0.01, 0.247]),
        ("fftip", [0.033, -0.01, 0.438]),
        ("mftip", [0.011, -0.01, 0.442]),
        ("rftip", [-0.011, -0.01, 0.438]),
        ("lftip", [-0.033, -0.01, 0.4295]),
        ("thtip", [0.102943, -0.0185, 0.344943]),
    ] {
        close(
            poses[hand.link_index(link).unwrap()].translation,
            &want,
            1e-6,
            link,
        );
    }
}

#[test]
fn fk_reproduces_every_reference_vector() {
    let Some(data) = shared() else { return };
    let reference = fk_reference(&data);
    let hand = HandModel::shadowhand().unwrap();
    let order: Vec<String> = reference["joint_order"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    assert_eq!(hand.joint_names(), order);
    let zero = grasp_with_joints(&hand, &[0.0; 24]);
    check_origins(
        &hand,
        &zero,
        reference["zero_pose_link_origins_in_forearm_frame"]
            .as_object()
            .unwrap(),
        "zero pose",
    );
    let mid = grasp_with_joints(&hand, &vec_of(&reference["mid_limit_q"]));
    check_origins(
        &hand,
        &mid,
        reference["mid_limit_tips_in_forearm_frame"]
            .as_object()
            .unwrap(),
        "mid-limit",
    );
    let mut cases: Vec<&serde_json::Value> = reference["grasp_cases"]
        .as_array()
        .unwrap()
        .iter()
        .collect();
    cases.push(&reference["real_multidex_sample"]);
    assert_eq!(cases.len(), 4);
    for case in cases {
        let q33 = vec_of(&case["q33"]);
        let what = case["source"].as_str().unwrap();
        check_origins(
            &hand,
            &q33,
            case["link_origins_object_frame"].as_object().unwrap(),
            what,
        );
        let r = rot6d_to_matrix(&q33[3..9].try_into().unwrap(), Rot6dDecoding::Symmetric);
        for (i, row) in case["R_robust6d_columns"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
        {
            close(
                r[i],
                &vec_of(row),
                1e-6,
                &format!("{what} rotation row {i}"),
            );
        }
    }
}

#[test]
fn builtin_matches_the_urdf_from_shared() {
    let Some(data) = shared() else { return };
    let builtin = HandModel::shadowhand().unwrap();
    let urdf = common::shared_urdf_hand(&data);
    assert_eq!(builtin.joint_names(), urdf.joint_names());
    assert_eq!(builtin.limits(), urdf.limits());
    let (bt, ut) = (builtin.tree(), urdf.tree());
    assert_eq!(bt.links(), ut.links());
    for (a, b) in bt.joints().iter().zip(ut.joints()) {
        assert_eq!(
            (a.name.as_str(), a.kind, a.parent, a.child, a.dof, a.limits),
            (b.name.as_str(), b.kind, b.parent, b.child, b.dof, b.limits)
        );
        assert_eq!(a.origin, b.origin, "{}", a.name);
        assert!(norm(sub(a.axis, b.axis)) < 1e-15, "{}", a.name);
    }
    let mut primitives = 0;
    for l in 0..bt.links().len() {
        let (a, b) = (builtin.collision(l), urdf.collision(l));
        if b.iter().any(|g| matches!(g.shape, Shape::Mesh { .. })) {
            continue; // distal links collide with their surface meshes (tests/surface.rs compares them)
        }
        assert_eq!(a.len(), b.len(), "link {}", bt.links()[l].name);
        for (ga, gb) in a.iter().zip(b) {
            assert_eq!(ga.shape, gb.shape, "link {}", bt.links()[l].name);
            assert!(norm(sub(ga.origin.translation, gb.origin.translation)) < 1e-15);
            primitives += 1;
        }
    }
    assert_eq!(primitives, 20);
    assert_eq!(urdf.surface().points.len(), 25 * 64);
}

/// The real MultiDex grasp on contactdb+alarm_clock: the hand's visual surface comes within 0.5 mm of the
/// mesh (0.23 mm per MULTIDEX_FORMAT.md), computed over every visual mesh vertex of the URDF hand.
#[test]
fn real_multidex_grasp_touches_the_alarm_clock() {
    let Some(data) = shared() else { return };
    let reference = fk_reference(&data);
    let q33 = vec_of(&reference["real_multidex_sample"]["q33"]);
    let hand = common::shared_urdf_hand(&data);
    let mesh = geom::load_mesh(data.join("multidex/objects/contactdb/alarm_clock/alarm_clock.stl"))
        .unwrap();
    let query = geom::MeshQuery::new(&mesh);
    let poses = hand.link_poses(&q33).unwrap();
    let mut min = f64::INFINITY;
    let mut deepest = f64::INFINITY;
    for (l, pose) in poses.iter().enumerate() {
        for g in hand.visual(l) {
            let m = g.to_link_mesh().unwrap();
            for &v in m.vertices() {
                let sd = query.signed_distance(pose.apply(v)).distance;
                min = min.min(sd.abs());
                deepest = deepest.min(sd);
            }
        }
    }
    println!(
        "alarm_clock: closest hand vertex {:.3} mm from the surface, deepest signed distance {:.3} mm",
        min * 1e3,
        deepest * 1e3
    );
    assert!(min < 0.5e-3, "{min}");
    // the 1,600 sampled surface points come close too (coarser than the vertices)
    let batch = hand.surface_points_batch(&q33).unwrap();
    let near = batch
        .points
        .iter()
        .map(|p| {
            query
                .closest_point(geom::vec3::from_f32(p.map(|c| c as f32)))
                .distance
        })
        .fold(f64::INFINITY, f64::min);
    assert!(near < 3e-3, "{near}");
}

/// The Isaac test hand (6 virtual joints + 24, meshes in metres, Z-up) loads through the same parser and
/// agrees with the built-in hand when its virtual joints are zero.
#[test]
fn isaac_movable_hand_loads_and_agrees() {
    let Some(data) = shared() else { return };
    let isaac = HandModel::from_urdf_file(
        data.join("shadowhand/isaac_movable_shadowhand/movable_shadowhand.urdf"),
        &HandOptions::default(),
    )
    .unwrap();
    assert_eq!(isaac.dof(), 30);
    assert_eq!(
        isaac.joint_names()[..6],
        ["move_x", "move_y", "move_z", "rot_r", "rot_p", "rot_y"]
    );
    let builtin = HandModel::shadowhand().unwrap();
    let reference = fk_reference(&data);
    let q24 = vec_of(&reference["mid_limit_q"]);
    let mut qi = vec![0.0; 30];
    for (i, name) in builtin.joint_names().iter().enumerate() {
        let j = isaac.joint_names().iter().position(|n| n == name).unwrap();
        qi[j] = q24[i];
    }
    let pb = builtin
        .link_poses(&grasp_with_joints(&builtin, &q24))
        .unwrap();
    let pi = isaac.link_poses(&grasp_with_joints(&isaac, &qi)).unwrap();
    let mut matched = 0;
    for (l, link) in builtin.tree().links().iter().enumerate() {
        let Some(k) = isaac.link_index(&link.name) else {
            continue;
        };
        assert!(
            norm(sub(pb[l].translation, pi[k].translation)) < 1e-9,
            "{}",
            link.name
        );
        matched += 1;
    }
    assert!(matched >= 25, "{matched}");
}

#[test]
fn batched_f32_and_f64_agree() {
    let hand = HandModel::shadowhand().unwrap();
    let mut batch = Vec::new();
    for i in 0..5 {
        let mut g = grasp_with_joints(&hand, &hand.limits().midpoint());
        g[0] = 0.01 * i as f64;
        g[3] = 1.0 + 0.1 * i as f64;
        g[7] = 0.9;
        batch.extend(g);
    }
    let b64 = hand.surface_points_batch(&batch).unwrap();
    let b32f: Vec<f32> = batch.iter().map(|&v| v as f32).collect();
    let b32 = hand.surface_points_batch(&b32f).unwrap();
    assert_eq!(b64.points.len(), 5 * 1600);
    for (a, b) in b64.points.iter().zip(&b32.points) {
        assert!(norm(sub(*a, b.map(|c| c as f64))) < 1e-6);
    }
    let poses = hand.link_poses_batch(&batch).unwrap();
    let g3 = &batch[3 * 33..4 * 33];
    assert_eq!(poses[3 * 30..4 * 30], hand.link_poses(g3).unwrap()[..]);
    assert!(hand.surface_points_batch(&batch[..40]).is_err());
    let mut bad = batch.clone();
    bad[5] = f64::NAN;
    assert!(hand.surface_points_batch(&bad).is_err());
}
