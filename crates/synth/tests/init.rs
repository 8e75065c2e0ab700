//! The initial palm faces the object, from outside it, and initial joints respect their limits.

use geom::vec3::{dot, norm, sub};
use geom::{load_mesh, shared_data_dir, MeshQuery};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use synth::pipeline::load_synth_hand;
use synth::{InitConfig, Initializer};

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
