//! The basis point set: the basis is uniform in its ball and fixed by its seed; the features are
//! the exact nearest-point distances.

mod common;

use baselines::BasisPointSet;

#[test]
fn basis_is_seeded_and_uniform_in_the_ball() {
    let (n, r) = (4096, 0.7);
    let a = BasisPointSet::new(n, r, 5).unwrap();
    assert_eq!(a, BasisPointSet::new(n, r, 5).unwrap());
    assert_ne!(a, BasisPointSet::new(n, r, 6).unwrap());
    let radii: Vec<f64> = a
        .points()
        .iter()
        .map(|p| p.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>().sqrt() / r)
        .collect();
    assert!(radii.iter().all(|&x| x <= 1.0 + 1e-6));
    // uniform volume density: P(|b| < u R) = u^3, so E|b| / R = 3/4 (std 0.19 / sqrt(n) = 0.003)
    let mean = radii.iter().sum::<f64>() / n as f64;
    assert!((mean - 0.75).abs() < 0.015, "mean radius {mean}");
    let inner = radii.iter().filter(|&&x| x < 0.5).count() as f64 / n as f64;
    assert!((inner - 0.125).abs() < 0.02, "share inside R/2: {inner}");
    // directions: the mean of the unit vectors is near 0
    let m: Vec<f64> = (0..3)
        .map(|i| a.points().iter().map(|p| f64::from(p[i])).sum::<f64>() / n as f64)
        .collect();
    assert!(m.iter().all(|v| v.abs() < 0.03 * r), "mean point {m:?}");
    assert!(BasisPointSet::new(0, r, 5).is_err());
    assert!(BasisPointSet::new(8, f64::NAN, 5).is_err());
}

#[test]
fn features_are_the_brute_force_nearest_distances() {
    let basis = BasisPointSet::new(500, 0.2, 1).unwrap();
    let cloud: Vec<[f32; 3]> = common::cloud(&mut common::rng(2), 700, [0.01, 0.0, -0.02])
        .into_iter()
        .map(|p| p.map(|v| v as f32))
        .collect();
    let f = basis.features(&cloud).unwrap();
    assert_eq!(f.len(), 500);
    for (b, got) in basis.points().iter().zip(&f) {
        let want = cloud
            .iter()
            .map(|p| {
                (0..3)
                    .map(|i| (f64::from(p[i]) - f64::from(b[i])).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        assert!((f64::from(*got) - want).abs() < 1e-6, "{got} vs {want}");
    }
    assert!(basis.features(&[]).is_err());
    assert!(basis.features(&[[f32::NAN, 0.0, 0.0]]).is_err());
}
