//! Property tests over random multivectors and random Pin(3,0,1) elements (f64, fixed seeds).
//!
//! Algebraic identities hold to 1e-9 relative; equivariance is checked under versors with 0 to 4
//! reflections, so reflections, rotations, translations and their compositions all occur.

use pga::{embed, Multivector, Versor};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

type Mv = Multivector<f64>;

fn mv_strategy() -> impl Strategy<Value = Mv> {
    proptest::array::uniform16(-3.0f64..3.0).prop_map(Multivector)
}

fn versor_strategy() -> impl Strategy<Value = Versor<f64>> {
    any::<u64>().prop_map(|seed| Versor::random_pin(&mut ChaCha8Rng::seed_from_u64(seed)))
}

/// Relative distance `|a - b|_max / max(1, |a|_max, |b|_max)`.
fn rel(a: &Mv, b: &Mv) -> f64 {
    let scale = 1.0f64.max(a.max_abs()).max(b.max_abs());
    (*a - *b).max_abs() / scale
}

fn runner(seed: u8) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases: 256,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]),
    )
}

const TOL: f64 = 1e-9;

#[test]
fn geometric_product_is_associative_and_distributive() {
    runner(1)
        .run(
            &(mv_strategy(), mv_strategy(), mv_strategy()),
            |(a, b, c)| {
                prop_assert!(rel(&((a * b) * c), &(a * (b * c))) < TOL);
                prop_assert!(rel(&(a * (b + c)), &(a * b + a * c)) < TOL);
                prop_assert!(rel(&((a + b) * c), &(a * c + b * c)) < TOL);
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn outer_product_is_the_grade_raising_part() {
    runner(2)
        .run(&(mv_strategy(), mv_strategy()), |(a, b)| {
            let mut expected = Mv::zero();
            for r in 0..=4 {
                for s in 0..=(4 - r) {
                    expected = expected + (a.grade(r) * b.grade(s)).grade(r + s);
                }
            }
            prop_assert!(rel(&a.outer(&b), &expected) < TOL);
            let (c, d) = (a.grade(1), b.grade(1));
            prop_assert!(
                rel(&c.outer(&d), &((c * d - d * c).scale(0.5))) < TOL,
                "vectors: a^b = (ab - ba)/2"
            );
            Ok(())
        })
        .unwrap();
}

#[test]
fn reverse_and_involution_are_anti_and_automorphisms() {
    runner(3)
        .run(&(mv_strategy(), mv_strategy()), |(a, b)| {
            prop_assert!(rel(&(a * b).reverse(), &(b.reverse() * a.reverse())) < TOL);
            prop_assert!(rel(&(a * b).involute(), &(a.involute() * b.involute())) < TOL);
            prop_assert!(rel(&a.reverse().reverse(), &a) == 0.0);
            Ok(())
        })
        .unwrap();
}

#[test]
fn dual_and_join_identities() {
    runner(4)
        .run(
            &(mv_strategy(), mv_strategy(), mv_strategy()),
            |(a, b, r)| {
                prop_assert!(rel(&a.dual().dual(), &a.involute()) == 0.0, "J(J(x)) = x^");
                prop_assert!(rel(&a.dual().undual(), &a) == 0.0, "undual inverts dual");
                let explicit = a.dual().outer(&b.dual()).dual().scale(r[14]);
                prop_assert!(
                    rel(&a.join(&b, &r), &explicit) < TOL,
                    "join = ref_e123 J(J(a)^J(b))"
                );
                prop_assert!(
                    rel(&a.join_kernel(&b), &a.regressive(&b).involute()) < TOL,
                    "join = involute(regressive)"
                );
                let sum = a.join_kernel(&(b + r));
                prop_assert!(
                    rel(&sum, &(a.join_kernel(&b) + a.join_kernel(&r))) < TOL,
                    "join is bilinear"
                );
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn join_of_points_is_the_line_through_them() {
    runner(5)
        .run(
            &(
                proptest::array::uniform3(-2.0f64..2.0),
                proptest::array::uniform3(-2.0f64..2.0),
            ),
            |(p, q)| {
                let reference = embed::point([0.0, 0.0, 0.0]);
                let line = embed::point(p).join(&embed::point(q), &reference);
                prop_assert!(
                    line.outer(&embed::point(p)).max_abs() < 1e-9,
                    "p lies on join(p, q)"
                );
                prop_assert!(
                    line.outer(&embed::point(q)).max_abs() < 1e-9,
                    "q lies on join(p, q)"
                );
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn products_are_pin_equivariant() {
    runner(6)
        .run(
            &(
                mv_strategy(),
                mv_strategy(),
                mv_strategy(),
                versor_strategy(),
            ),
            |(a, b, r, u)| {
                let (ua, ub, ur) = (u.apply(&a), u.apply(&b), u.apply(&r));
                prop_assert!(
                    rel(&u.apply(&(a * b)), &(ua * ub)) < TOL,
                    "geometric product"
                );
                prop_assert!(
                    rel(&u.apply(&a.outer(&b)), &ua.outer(&ub)) < TOL,
                    "outer product"
                );
                prop_assert!(
                    rel(&u.apply(&a.join(&b, &r)), &ua.join(&ub, &ur)) < TOL,
                    "join with reference"
                );
                for k in 0..=4 {
                    prop_assert!(
                        rel(&u.apply(&a.grade(k)), &ua.grade(k)) < TOL,
                        "grade projection"
                    );
                }
                let inner = a.inner(&b);
                prop_assert!(
                    (ua.inner(&ub) - inner).abs() < TOL * inner.abs().max(1.0),
                    "inner product is invariant"
                );
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn constant_reference_join_breaks_under_reflections_only() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let reference = embed::point([0.0, 0.0, 0.0]);
    let a = Multivector(core::array::from_fn(|i| (i as f64 * 0.37).sin()));
    let b = Multivector(core::array::from_fn(|i| (i as f64 * 0.91).cos()));
    for _ in 0..20 {
        let even = Versor::<f64>::random_motion(&mut rng);
        let lhs = even.apply(&a.join(&b, &reference));
        assert!(rel(&lhs, &even.apply(&a).join(&even.apply(&b), &reference)) < TOL);
        let odd = Versor::<f64>::random_reflections(&mut rng, 1);
        let lhs = odd.apply(&a.join(&b, &reference));
        let rhs = odd.apply(&a).join(&odd.apply(&b), &reference);
        assert!(
            rel(&lhs, &(-rhs)) < TOL,
            "a constant reference flips the sign under reflections"
        );
    }
}

#[test]
fn rigid_motion_round_trip_on_points() {
    runner(8)
        .run(
            &(
                proptest::array::uniform3(-5.0f64..5.0),
                proptest::array::uniform3(-5.0f64..5.0),
                any::<u64>(),
            ),
            |(p, t, seed)| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let rotation = Versor::<f64>::random_rotation(&mut rng);
                let q = embed::extract_quaternion(rotation.multivector());
                let r = embed::quaternion_to_matrix(q);
                let motion = Versor::rigid(q, t).unwrap();
                let got = motion.apply_point(p);
                for i in 0..3 {
                    let want = r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2] + t[i];
                    prop_assert!((got[i] - want).abs() < 1e-9, "R p + t: {got:?}");
                }
                let back = Versor::rotation_matrix(r).unwrap();
                let same_or_opposite = rel(back.multivector(), rotation.multivector())
                    .min(rel(&(-*back.multivector()), rotation.multivector()));
                prop_assert!(same_or_opposite < 1e-9, "matrix -> versor -> matrix");
                let d = motion.apply_direction([1.0, -2.0, 0.5]);
                for i in 0..3 {
                    let want = r[i][0] - 2.0 * r[i][1] + 0.5 * r[i][2];
                    prop_assert!(
                        (d[i] - want).abs() < 1e-9,
                        "directions rotate and ignore translation"
                    );
                }
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn versor_group_laws() {
    runner(9)
        .run(
            &(versor_strategy(), versor_strategy(), mv_strategy()),
            |(u, v, x)| {
                prop_assert!(
                    rel(&u.compose(&v).apply(&x), &u.apply(&v.apply(&x))) < TOL,
                    "rho_uv = rho_u rho_v"
                );
                prop_assert!(
                    rel(&u.inverse().apply(&u.apply(&x)), &x) < TOL,
                    "rho_u^-1 rho_u = id"
                );
                let p = [0.3, -1.2, 2.5];
                let image = u.apply(&embed::point(p));
                let expected_w = if u.is_odd() { -1.0 } else { 1.0 };
                prop_assert!(
                    (image[14] - expected_w).abs() < TOL,
                    "points keep |e123| = 1, sign = parity"
                );
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn bad_slices_are_errors_not_panics() {
    let err = Mv::from_slice(&[1.0; 15]).unwrap_err();
    assert_eq!(err.to_string(), "multivector: expected 16 values, got 15");
    assert!(Mv::from_slice(&[0.0; 16]).is_ok());
    assert!(Versor::<f64>::rotation([0.0; 4]).is_err());
    assert!(Versor::<f64>::rotation([f64::NAN, 0.0, 0.0, 1.0]).is_err());
    assert!(Versor::<f64>::reflection([0.0; 3], [1.0; 3]).is_err());
    let mirror = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
    assert!(embed::rotation_from_matrix(mirror)
        .unwrap_err()
        .to_string()
        .contains("det = -1"));
    assert!(
        Versor::from_multivector(embed::point([1.0, 2.0, 3.0]), false).is_err(),
        "odd element declared even"
    );
}

#[test]
fn nan_propagates() {
    let mut a = Mv::basis(0, 1.0);
    a[2] = f64::NAN;
    let b = Mv::basis(2, 1.0);
    assert!(
        (a * b)[0].is_nan(),
        "NaN e1 coefficient reaches the scalar of a e1"
    );
    assert!(!(a * b).is_finite());
}
