//! The initial palm faces the object, from outside it, and initial joints respect their limits;
//! the thumb-opposed contact rule puts the first contact on the thumb's pads, facing the fingers' pads.

use geom::vec3::{cross, dot, norm, sub};
use geom::{load_mesh, shared_data_dir, MeshQuery};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use synth::pipeline::load_synth_hand;
use synth::{ContactRule, InitConfig, Initializer};

#[test]
fn palm_faces_the_object() {
    let Some(data) = shared_data_dir() else {
        println!("skipped: no shared data");
        return;
    };
    let hand = load_synth_hand(None).unwrap();
    let mesh = load_mesh(data.join("multidex/objects/contactdb/mouse/mouse.stl")).unwrap();
    let query = MeshQuery::new(&mesh);
    let config = InitConfig::default();
    let init = Initializer::new(&hand, mesh.vertices(), config).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let palm = hand.palm;
    let limits = hand.model.limits();
    for _ in 0..100 {
        let s = init.sample(&mut rng);
        let poses = hand.model.link_poses(&s.grasp).unwrap();
        let pose = poses[palm.link];
        let center = pose.apply(palm.center);
        let normal = pose.rotate(palm.normal);
        let to_object = sub(init.center, center);
        let cos = dot(normal, to_object) / norm(to_object);
        assert!(
            cos >= config.max_tilt.cos() - 1e-9,
            "palm normal {:.1} deg off the object centre",
            cos.acos().to_degrees()
        );
        let d = query.signed_distance(center).distance;
        assert!(
            d >= config.gap_min - 1e-9,
            "palm centre {d:.4} m from the surface"
        );
        for (j, q) in s.grasp[9..].iter().enumerate() {
            assert!(*q >= limits.lower[j] && *q <= limits.upper[j]);
        }
    }
}

/// The pads are mostly the side of a phalanx that its joint's flexion presses into an object, as the
/// closure squeeze does: in the canonical posture, increasing the distal joint (FFJ1 ... THJ1,
/// flexion) moves at least 90% of the thumb's distal pads and at least 60% of every finger's along
/// their outward normal (the rest face the grasp centre from the finger tip's front, which flexion
/// moves sideways; measured: ff 13/15, mf 11/18, rf 17/19, lf 7/9, th 10/10). Every initial grasp's first contact lies on a thumb pad and the others
/// on the other pads.
#[test]
fn pads_face_the_flexion_and_the_thumb_takes_the_first_contact() {
    let hand = load_synth_hand(None).unwrap();
    let model = &hand.model;
    let tree = model.tree();
    let names: Vec<&str> = tree.links().iter().map(|l| l.name.as_str()).collect();
    let poses = tree.link_poses(&hand.canonical);
    let thumb = hand.pool(ContactRule::ThumbOpposed, 0);
    let others = hand.pool(ContactRule::ThumbOpposed, 1);
    assert!(thumb.iter().all(|&c| {
        let name = names[hand.candidates[c].link];
        name == "thmiddle" || name == "thdistal"
    }));
    assert!(others
        .iter()
        .all(|&c| !names[hand.candidates[c].link].starts_with("th")));
    for finger in ["ff", "mf", "rf", "lf", "th"] {
        let link = model.link_index(&format!("{finger}distal")).unwrap();
        let dof = (0..model.dof())
            .find(|&j| tree.dof_joint(j).child == link)
            .unwrap();
        let joint = tree.dof_joint(dof);
        let frame = poses[joint.child];
        let axis = frame.rotate(joint.axis);
        let pool = if finger == "th" { thumb } else { others };
        let pads: Vec<usize> = pool
            .iter()
            .copied()
            .filter(|&c| hand.candidates[c].link == link)
            .collect();
        assert!(!pads.is_empty(), "{finger}: no distal pads");
        let pressing = pads
            .iter()
            .filter(|&&c| {
                let lp = hand.candidates[c];
                let p = poses[link].apply(lp.local);
                let n = poses[link].rotate(hand.candidate_normals[c]);
                dot(cross(axis, sub(p, frame.translation)), n) > 0.0
            })
            .count();
        let share = if finger == "th" { 9 } else { 6 };
        assert!(
            pressing * 10 >= pads.len() * share,
            "{finger}: flexion presses {pressing} of {} distal pads",
            pads.len()
        );
    }

    let Some(data) = shared_data_dir() else {
        println!("skipped the initial-contact half: no shared data");
        return;
    };
    let mesh = load_mesh(data.join("multidex/objects/ycb/lemon/lemon.stl")).unwrap();
    let init = Initializer::new(&hand, mesh.vertices(), InitConfig::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..50 {
        let s = init.sample(&mut rng);
        assert!(thumb.contains(&s.contacts[0]));
        assert!(s.contacts[1..].iter().all(|c| others.contains(c)));
    }
}
