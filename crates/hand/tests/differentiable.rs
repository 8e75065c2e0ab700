//! The hand-written Jacobian and vector-Jacobian product against central finite differences (f64).

use hand::{rot6d_with_jacobian, HandModel, HandOptions, LinkPoint, Rot6dDecoding, Urdf};

/// A deterministic pseudo-random grasp inside the joint limits with an unnormalised, skewed 6D part.
fn grasp(hand: &HandModel, seed: u64) -> Vec<f64> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut g = vec![0.1 * next() - 0.05, 0.1 * next(), 0.2 * next() - 0.1];
    g.extend([
        1.3 * next() + 0.2,
        next() - 0.5,
        next() - 0.5,
        next() - 0.5,
        1.7 * next() + 0.3,
        next() - 0.5,
    ]);
    let l = hand.limits();
    for i in 0..hand.dof() {
        let (lo, hi) = (l.lower[i].max(-2.0), l.upper[i].min(2.0));
        g.push(lo + (hi - lo) * next());
    }
    g
}

fn max_rel_err(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / (1.0 + x.abs().max(y.abs())))
        .fold(0.0, f64::max)
}

fn check_model(hand: &HandModel, seeds: std::ops::Range<u64>) {
    let d = hand.grasp_dim();
    let points: Vec<LinkPoint> = hand.surface().points.iter().step_by(7).copied().collect();
    for seed in seeds {
        let g = grasp(hand, seed);
        let j = hand.points_with_jacobian(&g, &points).unwrap();
        let h = 1e-6;
        let mut fd = vec![0.0; points.len() * 3 * d];
        for k in 0..d {
            let (mut gp, mut gm) = (g.clone(), g.clone());
            gp[k] += h;
            gm[k] -= h;
            let xp = hand.transform_points(&gp, &points).unwrap();
            let xm = hand.transform_points(&gm, &points).unwrap();
            for i in 0..points.len() {
                for a in 0..3 {
                    fd[(i * 3 + a) * d + k] = (xp[i][a] - xm[i][a]) / (2.0 * h);
                }
            }
        }
        let err = max_rel_err(&j.jacobian, &fd);
        assert!(
            err < 1e-7,
            "seed {seed}: Jacobian vs finite differences {err:.2e}"
        );
        // VJP == Jᵀ v for a fixed v, and == the directional derivative of <v, x(g)>
        let v: Vec<[f64; 3]> = (0..points.len())
            .map(|i| {
                [
                    (i as f64 * 0.37).sin(),
                    (i as f64 * 0.11).cos(),
                    0.5 - (i % 3) as f64 * 0.25,
                ]
            })
            .collect();
        let vjp = hand.points_vjp(&g, &points, &v).unwrap();
        let jtv: Vec<f64> = (0..d)
            .map(|k| {
                (0..points.len())
                    .map(|i| {
                        (0..3)
                            .map(|a| j.jacobian[(i * 3 + a) * d + k] * v[i][a])
                            .sum::<f64>()
                    })
                    .sum()
            })
            .collect();
        let err = max_rel_err(&vjp, &jtv);
        assert!(err < 1e-12, "seed {seed}: VJP vs Jᵀv {err:.2e}");
    }
}

#[test]
fn shadowhand_jacobian_and_vjp_match_finite_differences() {
    let hand = HandModel::shadowhand().unwrap();
    check_model(&hand, 0..4);
    let gs = HandModel::shadowhand_with(&HandOptions {
        decoding: Rot6dDecoding::GramSchmidt,
        ..HandOptions::default()
    })
    .unwrap();
    check_model(&gs, 10..12);
}

#[test]
fn prismatic_and_continuous_joints_differentiate() {
    let urdf = Urdf::parse(
        r#"<robot name="slider">
          <link name="base"><visual><geometry><box size="0.02 0.02 0.02"/></geometry></visual></link>
          <link name="carriage"><visual><origin xyz="0 0 0.01"/><geometry><sphere radius="0.01"/></geometry></visual></link>
          <link name="wheel"><visual><geometry><cylinder radius="0.02" length="0.01"/></geometry></visual></link>
          <joint name="slide" type="prismatic"><parent link="base"/><child link="carriage"/>
            <origin xyz="0.1 0 0" rpy="0.3 0.2 0.1"/><axis xyz="1 1 0"/><limit lower="-0.1" upper="0.2"/></joint>
          <joint name="spin" type="continuous"><parent link="carriage"/><child link="wheel"/>
            <origin xyz="0 0.05 0"/><axis xyz="0 0 1"/></joint>
        </robot>"#,
        "slider test URDF",
    )
    .unwrap();
    let hand = HandModel::from_urdf(&urdf, &HandOptions::default()).unwrap();
    assert_eq!(hand.joint_names(), ["slide", "spin"]);
    assert_eq!(hand.limits().upper[1], f64::INFINITY);
    check_model(&hand, 0..3);
}

#[test]
fn batched_vjp_matches_single() {
    let hand = HandModel::shadowhand().unwrap();
    let (g0, g1) = (grasp(&hand, 1), grasp(&hand, 2));
    let p = hand.surface().points.len();
    let grad: Vec<[f64; 3]> = (0..2 * p).map(|i| [1.0, (i % 5) as f64, -0.5]).collect();
    let batch: Vec<f64> = g0.iter().chain(&g1).copied().collect();
    let out = hand.surface_vjp_batch(&batch, &grad).unwrap();
    let single = hand
        .points_vjp(&g1, &hand.surface().points, &grad[p..])
        .unwrap();
    assert_eq!(out[33..], single[..]);
    assert!(hand.surface_vjp_batch(&batch, &grad[1..]).is_err());
}

#[test]
fn rotation_jacobian_matches_finite_differences() {
    let r6 = [1.97, 0.2, -0.4, 0.5, 2.5, 0.3];
    for decoding in [Rot6dDecoding::Symmetric, Rot6dDecoding::GramSchmidt] {
        let (r, dr) = rot6d_with_jacobian(&r6, decoding);
        assert_eq!(r, hand::rot6d_to_matrix(&r6, decoding));
        for k in 0..6 {
            let (mut p, mut m) = (r6, r6);
            p[k] += 1e-6;
            m[k] -= 1e-6;
            let (rp, rm) = (
                hand::rot6d_to_matrix(&p, decoding),
                hand::rot6d_to_matrix(&m, decoding),
            );
            for a in 0..3 {
                for c in 0..3 {
                    let fd = (rp[a][c] - rm[a][c]) / 2e-6;
                    assert!(
                        (fd - dr[k][a][c]).abs() < 1e-8,
                        "{decoding:?} k {k}: {fd} vs {}",
                        dr[k][a][c]
                    );
                }
            }
        }
    }
}
