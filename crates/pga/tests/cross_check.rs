//! The numeric examples of the GATr reference code (products and cross-check vectors) reproduced in
//! f64 to 1e-12
//! (1e-6 where the notes print six decimals).

use pga::blade::{self, NAMES};
use pga::equivariant::{self, apply_linear_basis, linear_basis};
use pga::tables::{self, GEOMETRIC_PRODUCT_TERMS, JOIN_TERMS, OUTER_PRODUCT_TERMS};
use pga::{embed, Multivector, Versor};

type Mv = Multivector<f64>;

fn assert_mv(got: &Mv, want: [f64; 16], tol: f64, what: &str) {
    for i in 0..16 {
        assert!(
            (got[i] - want[i]).abs() <= tol,
            "{what}: component {} ({}) is {}, expected {}\n got {:?}",
            i,
            NAMES[i],
            got[i],
            want[i],
            got.0
        );
    }
}

/// A multivector from (blade name, coefficient) pairs.
fn mv(parts: &[(&str, f64)]) -> Mv {
    let mut x = Mv::zero();
    for (name, v) in parts {
        let i = NAMES.iter().position(|n| n == name).expect("blade name");
        x[i] += v;
    }
    x
}

fn e(name: &str) -> Mv {
    mv(&[(name, 1.0)])
}

fn x_vec() -> Mv {
    Multivector(core::array::from_fn(|i| (i + 1) as f64))
}

fn y_vec() -> Mv {
    Multivector(core::array::from_fn(
        |i| if i % 2 == 0 { 1.0 } else { -1.0 } * (i + 1) as f64 / 2.0,
    ))
}

#[test]
fn table_sizes_match_the_basis_rule() {
    assert_eq!(tables::GEOMETRIC_PRODUCT.len(), GEOMETRIC_PRODUCT_TERMS);
    assert_eq!(GEOMETRIC_PRODUCT_TERMS, 192);
    assert_eq!(tables::OUTER_PRODUCT.len(), OUTER_PRODUCT_TERMS);
    assert_eq!(OUTER_PRODUCT_TERMS, 81);
    assert_eq!(tables::JOIN.len(), JOIN_TERMS);
    assert_eq!(JOIN_TERMS, 81);
    let dense = tables::dense(&tables::GEOMETRIC_PRODUCT);
    let nonzero = dense
        .iter()
        .flatten()
        .flatten()
        .filter(|v| **v != 0.0)
        .count();
    assert_eq!(nonzero, 192, "no duplicate (out, left, right) entries");
    for t in &tables::GEOMETRIC_PRODUCT {
        assert!(t.sign == 1 || t.sign == -1);
        let shares_e0 = blade::has_e0(t.left as usize) && blade::has_e0(t.right as usize);
        assert!(!shares_e0, "pairs sharing e0 vanish");
    }
}

#[test]
fn unit_products_of_blades() {
    type Case<'a> = (&'a str, &'a str, &'a [(&'a str, f64)]);
    let cases: &[Case] = &[
        ("e0", "e0", &[]),
        ("e1", "e1", &[("1", 1.0)]),
        ("e12", "e12", &[("1", -1.0)]),
        ("e123", "e123", &[("1", -1.0)]),
        ("e0123", "e0123", &[]),
        ("e2", "e1", &[("e12", -1.0)]),
        ("e1", "e0", &[("e01", -1.0)]),
        ("e0", "e123", &[("e0123", 1.0)]),
        ("e123", "e0", &[("e0123", -1.0)]),
        ("e023", "e1", &[("e0123", 1.0)]),
        ("e13", "e2", &[("e123", -1.0)]),
        ("e3", "e12", &[("e123", 1.0)]),
        ("e01", "e12", &[("e02", 1.0)]),
        ("e12", "e01", &[("e02", -1.0)]),
        ("e13", "e23", &[("e12", -1.0)]),
        ("e123", "e1", &[("e23", 1.0)]),
    ];
    for (a, b, want) in cases {
        let got = e(a) * e(b);
        assert_mv(&got, mv(want).0, 0.0, &format!("{a} * {b}"));
    }
}

#[test]
fn products_of_small_multivectors() {
    let a = mv(&[("1", 1.0), ("e1", 2.0), ("e12", 3.0)]);
    let b = mv(&[("e2", 1.0), ("e0", -1.0)]);
    let ab = mv(&[
        ("e0", -1.0),
        ("e1", 3.0),
        ("e2", 1.0),
        ("e01", 2.0),
        ("e12", 2.0),
        ("e012", -3.0),
    ]);
    let ba = mv(&[
        ("e0", -1.0),
        ("e1", -3.0),
        ("e2", 1.0),
        ("e01", -2.0),
        ("e12", -2.0),
        ("e012", -3.0),
    ]);
    assert_mv(&(a * b), ab.0, 1e-12, "(1+2e1+3e12)(e2-e0)");
    assert_mv(&(b * a), ba.0, 1e-12, "(e2-e0)(1+2e1+3e12)");
    let c = mv(&[("e1", 1.0), ("e2", 2.0)]);
    let d = mv(&[("e2", 1.0), ("e3", 1.0), ("e0", 5.0)]);
    let cd = mv(&[
        ("1", 2.0),
        ("e01", -5.0),
        ("e02", -10.0),
        ("e12", 1.0),
        ("e13", 1.0),
        ("e23", 2.0),
    ]);
    let c_wedge_d = mv(&[
        ("e01", -5.0),
        ("e02", -10.0),
        ("e12", 1.0),
        ("e13", 1.0),
        ("e23", 2.0),
    ]);
    assert_mv(&(c * d), cd.0, 1e-12, "(e1+2e2)(e2+e3+5e0)");
    assert_mv(&c.outer(&d), c_wedge_d.0, 1e-12, "(e1+2e2)^(e2+e3+5e0)");
}

#[test]
fn generic_bilinear_vectors() {
    let (x, y) = (x_vec(), y_vec());
    let gp = [
        -154., -210., -148., 0., -116., -187., -187., -153., -38., 0., 166., 155., -1., 205., 133.,
        184.,
    ];
    assert_mv(&(x * y), gp, 1e-12, "x y");
    let wedge = [
        0.5, 0., 3., 0., 5., 6., 7., 10., -3., 0., 31., -45., -7., 67., 133., 184.,
    ];
    assert_mv(&x.outer(&y), wedge, 1e-12, "x ^ y");
    assert!((x.inner(&y) - 173.0).abs() <= 1e-12);
    let rev = [
        1., 2., 3., 4., 5., -6., -7., -8., -9., -10., -11., -12., -13., -14., -15., 16.,
    ];
    assert_mv(&x.reverse(), rev, 0.0, "~x");
    let inv = [
        1., -2., -3., -4., -5., 6., 7., 8., 9., 10., 11., -12., -13., -14., -15., 16.,
    ];
    assert_mv(&x.involute(), inv, 0.0, "x^");
    let dual = [
        16., -15., 14., -13., 12., 11., -10., 9., 8., -7., 6., -5., 4., -3., 2., 1.,
    ];
    assert_mv(&x.dual(), dual, 0.0, "J(x)");
    let reference = embed::point([0.3, -2.0, 5.0]);
    let join = [
        184., 303., 237., -41., -283., 60., 0., -310., 180., -160., 210., 192., 0., 224., 0., -128.,
    ];
    assert_mv(&x.join(&y, &reference), join, 1e-12, "join(x, y; e123 = 1)");
    let explicit = x.dual().outer(&y.dual()).dual();
    assert_mv(
        &x.join_kernel(&y),
        explicit.0,
        1e-12,
        "join kernel = J(J(x)^J(y))",
    );
}

#[test]
fn dual_sign_table_is_the_right_complement() {
    let f = [
        1., -1., 1., -1., 1., 1., -1., 1., 1., -1., 1., -1., 1., -1., 1., 1.,
    ];
    for (i, sign) in f.iter().enumerate() {
        assert_eq!(f64::from(tables::DUAL_SIGN[i]), *sign, "F[{i}]");
    }
    for (j, name) in NAMES.iter().enumerate() {
        let b = Mv::basis(j, 1.0);
        assert_mv(
            &b.outer(&b.dual()),
            e("e0123").0,
            0.0,
            &format!("{name} ^ J({name})"),
        );
    }
}

#[test]
fn linear_basis_maps_on_x() {
    let basis = linear_basis::<f64>();
    let x = x_vec();
    let expected: [&[(usize, f64)]; 9] = [
        &[(0, 1.0)],
        &[(1, 1.0), (2, 1.5), (3, 2.0), (4, 2.5)],
        &[
            (5, 2.449490),
            (6, 2.857738),
            (7, 3.265986),
            (8, 3.674235),
            (9, 4.082483),
            (10, 4.490731),
        ],
        &[(11, 6.0), (12, 6.5), (13, 7.0), (14, 7.5)],
        &[(15, 16.0)],
        &[(1, 1.0)],
        &[(5, 1.732051), (6, 2.309401), (7, 2.886751)],
        &[(11, 5.196152), (12, 5.773503), (13, 6.350853)],
        &[(15, 15.0)],
    ];
    for (a, nonzero) in expected.iter().enumerate() {
        let mut want = [0.0; 16];
        for (i, v) in nonzero.iter() {
            want[*i] = *v;
        }
        assert_mv(
            &apply_linear_basis(&basis, a, &x),
            want,
            1e-6,
            &format!("basis map {a}"),
        );
    }
}

#[test]
fn geometry_examples() {
    let p = embed::point([1.0, 2.0, 3.0]);
    assert_mv(
        &p,
        mv(&[("e012", -3.0), ("e013", 2.0), ("e023", -1.0), ("e123", 1.0)]).0,
        0.0,
        "P(1,2,3)",
    );
    let t = embed::translation([0.5, -1.0, 2.0]);
    assert_mv(
        &t,
        mv(&[("1", 1.0), ("e01", -0.25), ("e02", 0.5), ("e03", -1.0)]).0,
        0.0,
        "T(0.5,-1,2)",
    );
    let tp = Versor::translation([0.5, -1.0, 2.0]).apply(&p);
    assert_mv(
        &tp,
        mv(&[("e012", -5.0), ("e013", 1.0), ("e023", -1.5), ("e123", 1.0)]).0,
        1e-12,
        "T P ~T",
    );
    assert_mv(
        &tp,
        embed::point([1.5, 1.0, 5.0]).0,
        1e-12,
        "T P ~T = P(1.5, 1, 5)",
    );
    let h = 0.5f64.sqrt();
    let r = Versor::rotation([0.0, 0.0, h, h]).unwrap();
    assert_mv(
        r.multivector(),
        mv(&[("1", h), ("e12", -h)]).0,
        1e-12,
        "R(90 deg about z)",
    );
    let rp = r.apply(&p);
    assert_mv(
        &rp,
        mv(&[("e012", -3.0), ("e013", 1.0), ("e023", 2.0), ("e123", 1.0)]).0,
        1e-12,
        "R P ~R",
    );
    assert_mv(
        &rp,
        embed::point([-2.0, 1.0, 3.0]).0,
        1e-12,
        "R P ~R = P(-2, 1, 3)",
    );
    let motor = Versor::translation([1.0, 0.0, 0.0]).compose(&r);
    let want = mv(&[("1", h), ("e01", -0.353553), ("e02", 0.353553), ("e12", -h)]);
    assert_mv(motor.multivector(), want.0, 1e-6, "T(1,0,0) R");
    let moved = motor.apply_point([1.0, 2.0, 3.0]);
    for (a, b) in moved.iter().zip([-1.0, 1.0, 3.0]) {
        assert!(
            (a - b).abs() < 1e-12,
            "motor maps (1,2,3) to (-1,1,3), got {moved:?}"
        );
    }
    let plane = embed::plane([0.0, 0.0, 1.0], [0.0, 0.0, 2.0]);
    assert_mv(
        &plane,
        mv(&[("e3", 1.0), ("e0", -2.0)]).0,
        0.0,
        "plane z = 2",
    );
    let reflected = Versor::reflection([0.0, 0.0, 1.0], [0.0, 0.0, 2.0])
        .unwrap()
        .apply(&p);
    let want = mv(&[("e012", 1.0), ("e013", -2.0), ("e023", 1.0), ("e123", -1.0)]);
    assert_mv(&reflected, want.0, 1e-12, "reflection of P(1,2,3) in z = 2");
    let q = embed::extract_point(&reflected);
    assert!((q[0] - 1.0).abs() < 1e-12 && (q[1] - 2.0).abs() < 1e-12 && (q[2] - 1.0).abs() < 1e-12);
}

#[test]
fn join_examples() {
    let canonical = mv(&[("e123", 1.0), ("e0123", 1.0)]);
    let origin = embed::point([0.0, 0.0, 0.0]);
    let line = origin.join(&embed::point([1.0, 0.0, 0.0]), &canonical);
    assert_mv(&line, e("e23").0, 1e-12, "join(P(0), P(1,0,0))");
    let plane = line.join(&embed::point([0.0, 1.0, 0.0]), &canonical);
    assert_mv(&plane, mv(&[("e3", -1.0)]).0, 1e-12, "join(line, P(0,1,0))");
    let (o, v) = ([0.5, -1.0, 2.0], [0.3, 0.7, -1.1]);
    let m = [
        o[1] * v[2] - o[2] * v[1],
        o[2] * v[0] - o[0] * v[2],
        o[0] * v[1] - o[1] * v[0],
    ];
    let ray = mv(&[
        ("e01", m[0]),
        ("e02", m[1]),
        ("e03", m[2]),
        ("e12", v[2]),
        ("e13", -v[1]),
        ("e23", v[0]),
    ]);
    let joined = embed::point(o).join(
        &embed::point([o[0] + v[0], o[1] + v[1], o[2] + v[2]]),
        &canonical,
    );
    assert_mv(&joined, ray.0, 1e-12, "Pluecker ray = join(P(o), P(o + v))");
}

#[test]
fn distance_features() {
    let q = embed::point([1.0, 2.0, 3.0]);
    let k = embed::point([-0.5, 4.0, 1.0]);
    let dot = |a: [f64; 5], b: [f64; 5]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let exact = dot(
        equivariant::query_distance_features(&q, 0.0),
        equivariant::key_distance_features(&k, 0.0),
    );
    assert!(
        (exact + 10.25).abs() < 1e-12,
        "phi . psi = -|dp|^2, got {exact}"
    );
    let phi = equivariant::query_distance_features(&q, 1e-3);
    let psi = equivariant::key_distance_features(&k, 1e-3);
    assert!(
        (dot(phi, psi) + 10.2091).abs() < 1e-4,
        "with eps: {}",
        dot(phi, psi)
    );
    for (a, b) in phi
        .iter()
        .zip([13.972042, 0.998003, -2.994009, 1.996006, -0.998003])
    {
        assert!((a - b).abs() < 1e-6, "phi {phi:?}");
    }
    for (a, b) in psi
        .iter()
        .zip([-0.998003, -17.215552, -1.996006, 7.984024, 0.998003])
    {
        assert!((a - b).abs() < 1e-6, "psi {psi:?}");
    }
}

#[test]
fn layer_norm_example() {
    let channels = [
        embed::point([1.0, 2.0, 3.0]),
        mv(&[("1", 2.0), ("e1", 2.0), ("e0", 7.0)]),
    ];
    let normed = equivariant::layer_norm(&channels, 0.01);
    let s = 1.0 / 4.5f64.sqrt();
    assert!((s - 0.471405).abs() < 1e-6);
    for (c, n) in channels.iter().zip(&normed) {
        assert_mv(n, c.scale(s).0, 1e-12, "layer norm");
    }
}
