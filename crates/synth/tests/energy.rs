//! Energy gradient against central finite differences (f64), on a real MultiDex object's SDF.

use geom::vec3::{from_f32, Vec3};
use geom::{load_mesh, sample_surface, shared_data_dir, SdfOptions, SignedDistanceField};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use synth::pipeline::load_synth_hand;
use synth::{EnergyWeights, GraspEnergy, InitConfig, Initializer, TrilinearField};

#[test]
fn gradient_matches_finite_differences() {
    let Some(data) = shared_data_dir() else {
        println!("skipped: no shared data");
        return;
    };
    let hand = load_synth_hand(None).unwrap();
    let mesh = load_mesh(data.join("multidex/objects/contactdb/apple/apple.stl")).unwrap();
    let grid = SignedDistanceField::build(
        &mesh,
        &SdfOptions {
            resolution: 24,
            padding: 0.05,
        },
    )
    .unwrap();
    let field = TrilinearField::from_grid(&grid);
    let surface = synth::ObjectPoints::new(
        sample_surface(&mesh, 256, 1)
            .points_f32()
            .into_iter()
            .map(from_f32)
            .collect(),
    );
    let mut checked_pen = false;
    let mut checked_wrap = false;
    let w0 = EnergyWeights {
        fc: 0.0,
        dis: 0.0,
        pen: 0.0,
        spen: 0.0,
        joints: 0.0,
        wrap: 0.0,
    };
    for (name, weights) in [
        ("fc", EnergyWeights { fc: 1.0, ..w0 }),
        ("dis", EnergyWeights { dis: 1.0, ..w0 }),
        ("pen", EnergyWeights { pen: 1.0, ..w0 }),
        ("spen", EnergyWeights { spen: 1.0, ..w0 }),
        ("joints", EnergyWeights { joints: 1.0, ..w0 }),
        ("wrap", EnergyWeights { wrap: 1.0, ..w0 }),
        ("all", EnergyWeights::default()),
        (
            "all with wrap",
            EnergyWeights {
                wrap: 10.0,
                ..EnergyWeights::default()
            },
        ),
    ] {
        let energy = GraspEnergy {
            hand: &hand,
            field: &field,
            object_points: &surface,
            weights,
        };
        let init = Initializer::new(
            &hand,
            mesh.vertices(),
            InitConfig {
                gap_min: -0.03,
                gap_max: 0.0,
                ..InitConfig::default()
            },
        )
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..4 {
            let s = init.sample(&mut rng);
            let mut g = s.grasp.clone();
            let limits = hand.model.limits();
            for (j, q) in g[9..].iter_mut().enumerate() {
                // step off the relu kinks at the limits, where the energy has no derivative
                *q = q.clamp(limits.lower[j] + 1e-3, limits.upper[j] - 1e-3);
            }
            g[12] = limits.upper[3] + 0.05;
            let (t, grad) = energy.energy_and_gradient(&g, &s.contacts).unwrap();
            checked_pen |= t.pen > 0.0 && t.joints > 0.0;
            checked_wrap |= name == "wrap" && t.wrap > 0.0 && grad.iter().any(|g| *g != 0.0);
            let h = 1e-6;
            let mut worst: f64 = 0.0;
            for k in 0..g.len() {
                let (mut a, mut b) = (g.clone(), g.clone());
                a[k] += h;
                b[k] -= h;
                let fd = (energy.energy(&a, &s.contacts).unwrap().total
                    - energy.energy(&b, &s.contacts).unwrap().total)
                    / (2.0 * h);
                let err = (fd - grad[k]).abs() / (1.0 + fd.abs());
                worst = worst.max(err);
            }
            assert!(
                worst < 1e-3,
                "{name}: worst relative FD error {worst:.3e} (terms {t:?})"
            );
        }
    }
    assert!(
        checked_pen,
        "no sample exercised penetration and joint-limit terms"
    );
    assert!(checked_wrap, "no sample drew a link onto the surface");
}

/// Outside the box `may_be_inside` bounds, the field is non-negative at every point tried, and the
/// box is not empty: the energy may skip those points without changing a value.
#[test]
fn points_outside_the_inside_box_never_penetrate() {
    let Some(data) = shared_data_dir() else {
        println!("skipped: no shared data");
        return;
    };
    let mesh = load_mesh(data.join("multidex/objects/ycb/lemon/lemon.stl")).unwrap();
    let grid = SignedDistanceField::build(
        &mesh,
        &SdfOptions {
            resolution: 32,
            padding: 0.05,
        },
    )
    .unwrap();
    let field = TrilinearField::from_grid(&grid);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut skipped, mut inside) = (0, 0);
    for _ in 0..200_000 {
        let p: Vec3 = [0; 3].map(|_| rand::Rng::random_range(&mut rng, -0.12..0.12));
        let d = field.distance(p);
        if d < 0.0 {
            inside += 1;
        }
        if !field.may_be_inside(p) {
            skipped += 1;
            assert!(d >= 0.0, "{p:?}: d = {d} outside the inside box");
        }
    }
    assert!(
        inside > 0 && skipped > inside,
        "inside {inside}, skipped {skipped}"
    );
}
