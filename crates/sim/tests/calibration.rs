//! Free-object calibration: with no hand, the load alone moves the object by the protocol's figures.

mod common;

use sim::object::{DecompositionCache, ObjectModel};
use sim::protocol::{Load, Protocol};
use sim::scene::{ObjectStep, Scene};
use sim::trial::{push_test, Pushes};

/// The displacement over the first load the test runs (from rest); the order of the six follows
/// the object's scene frame (`sim::frame`).
fn first_run(object: &ObjectModel, outcome: &sim::trial::PushOutcome) -> f64 {
    outcome.displacement_m[object.frame().loads()[0].0]
}

#[test]
fn isaac_free_object_moves_3_8_to_4_5_cm_in_60_steps() {
    let params = Protocol::Isaac.params(60);
    let object = common::box_object();
    let mut scene = Scene::object_only(&params, &object);
    // mass = density x hull volume; the force is 5000 x mesh volume, so a = 0.5 m/s^2
    let volume = 0.05 * 0.06 * 0.07;
    assert!((scene.object_mass() - 10_000.0 * volume).abs() < 1e-3 * 10_000.0 * volume);
    let expected = common::physx_free_motion(0.5, 10.0, 1.0 / 60.0, 60);
    // from rest (the first direction)
    let outcome = push_test(&params, &object, &mut scene, Pushes::All);
    let d = first_run(&object, &outcome);
    assert!((0.038..=0.045).contains(&d), "{d} m");
    assert!(
        (d - expected).abs() < 2e-4,
        "{d} m vs PhysX-discretised {expected} m"
    );
    assert!(!outcome.success, "a free object must fail");
    // back to back, later directions start with the previous one's velocity
    for (k, d) in outcome.displacement_m.iter().enumerate() {
        assert!(*d > 0.02 && *d < 0.045, "direction {k}: {d} m");
    }
    // GenDexGrasp's 50 steps: 3.1-3.7 cm
    let mut scene = Scene::object_only(&Protocol::Isaac.params(50), &object);
    let d50 = first_run(
        &object,
        &push_test(
            &Protocol::Isaac.params(50),
            &object,
            &mut scene,
            Pushes::All,
        ),
    );
    assert!((0.031..=0.037).contains(&d50), "{d50}");
}

/// A finely tessellated sphere (tens of thousands of vertices, like the scanned ContactDB meshes)
/// must get its full mass: parry's polyhedron of such a hull is broken unless the hull is capped.
#[test]
fn a_fine_mesh_gets_its_mass_and_moves_like_the_box() {
    let mesh = geom::primitives::sphere_mesh(0.04, 300).unwrap();
    assert!(mesh.vertices().len() > 20_000, "{}", mesh.vertices().len());
    let volume = mesh.volume().abs();
    let object = ObjectModel::new("sphere", mesh, &DecompositionCache::in_memory()).unwrap();
    for part in &object.decomposition().parts {
        assert!(
            part.len() <= sim::object::MAX_HULL_VERTICES,
            "{}",
            part.len()
        );
    }
    let params = Protocol::Isaac.params(60);
    let mut scene = Scene::object_only(&params, &object);
    let ratio = scene.object_mass() / (params.object_density * volume);
    // 64 vertices on a sphere keep about 95 % of its volume
    assert!((0.9..=1.0).contains(&ratio), "mass ratio {ratio}");
    let d = first_run(
        &object,
        &push_test(&params, &object, &mut scene, Pushes::All),
    );
    assert!((0.038..=0.045).contains(&d), "{d} m");
}

#[test]
fn isaac_without_damping_moves_25_cm() {
    let mut params = Protocol::Isaac.params(60);
    params.load_damping.linear = 0.0;
    params.load_damping.angular = 0.0;
    let object = common::box_object();
    let mut scene = Scene::object_only(&params, &object);
    let d = first_run(
        &object,
        &push_test(&params, &object, &mut scene, Pushes::All),
    );
    assert!((d - 0.254).abs() < 0.003, "{d}");
}

#[test]
fn strict_free_object_falls_half_a_t_squared() {
    let params = Protocol::Strict.params(60);
    let Load::Acceleration(a) = params.load else {
        panic!("strict loads by acceleration");
    };
    let object = common::box_object();
    let mut scene = Scene::object_only(&params, &object);
    let outcome = push_test(&params, &object, &mut scene, Pushes::All);
    let t = 60.0 / 60.0;
    let expected = 0.5 * a * t * t;
    for d in outcome.displacement_m {
        assert!((d - expected).abs() < 0.01 * expected, "{d} vs {expected}");
    }
    // the explicit scheme would overshoot by 1/N = 1.7 %
    let mut scene = Scene::object_only(&params, &object);
    for _ in 0..60 {
        scene.step(ObjectStep::Explicit {
            force: [a * scene.object_mass(), 0.0, 0.0],
            damping: params.load_damping,
        });
    }
    let explicit = scene.object_pose().translation.x as f64;
    assert!(
        (explicit / expected - 61.0 / 60.0).abs() < 2e-3,
        "{explicit}"
    );
}
