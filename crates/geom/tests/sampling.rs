//! Surface sampling, farthest point sampling and kNN.

use geom::{fps, knn, primitives, sample_surface, MeshQuery, DEFAULT_OBJECT_POINTS};

#[test]
fn samples_lie_on_surface_area_weighted_and_deterministic() {
    // box 0.02 x 0.04 x 0.08: face areas in proportion x-faces : y-faces : z-faces = 32 : 16 : 8
    let mesh = primitives::box_mesh([0.01, 0.02, 0.04]).unwrap();
    let n = 20_000;
    let s = sample_surface(&mesh, n, 7);
    assert_eq!(s.len(), n);
    assert_eq!(s, sample_surface(&mesh, n, 7));
    assert_ne!(s.points, sample_surface(&mesh, n, 8).points);
    let q = MeshQuery::new(&mesh);
    let mut per_axis = [0usize; 3];
    for (p, nrm) in s.points.iter().zip(&s.normals) {
        assert!(q.closest_point(*p).distance < 1e-12);
        let axis = (0..3).find(|&k| nrm[k].abs() > 0.99).unwrap();
        assert!(
            (p[axis].abs() - [0.01, 0.02, 0.04][axis]).abs() < 1e-12,
            "normal is not the face's"
        );
        per_axis[axis] += 1;
    }
    let expect = [32.0 / 56.0, 16.0 / 56.0, 8.0 / 56.0];
    for k in 0..3 {
        let frac = per_axis[k] as f64 / n as f64;
        assert!(
            (frac - expect[k]).abs() < 0.015,
            "axis {k}: {frac} vs {}",
            expect[k]
        );
    }
    assert_eq!(DEFAULT_OBJECT_POINTS, 2048);
}

fn min_pairwise(points: &[[f32; 3]], idx: &[usize]) -> f32 {
    let mut m = f32::INFINITY;
    for (a, &i) in idx.iter().enumerate() {
        for &j in &idx[a + 1..] {
            let d: f32 = (0..3).map(|k| (points[i][k] - points[j][k]).powi(2)).sum();
            m = m.min(d.sqrt());
        }
    }
    m
}

#[test]
fn fps_is_deterministic_distinct_and_well_spread() {
    let mesh = primitives::sphere_mesh(0.05, 32).unwrap();
    let pts = sample_surface(&mesh, 4000, 1).points_f32();
    let a = fps(&pts, 256, 3).unwrap();
    assert_eq!(a, fps(&pts, 256, 3).unwrap());
    let mut sorted = a.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), 256);
    // farthest-point sets are at least as spread as the first 256 random samples, by a wide margin
    let random: Vec<usize> = (0..256).collect();
    assert!(min_pairwise(&pts, &a) > 2.0 * min_pairwise(&pts, &random));
    assert!(fps(&pts, 4001, 0).is_err());
    assert!(fps(&pts, 0, 0).unwrap().is_empty());
}

#[test]
fn knn_matches_brute_force() {
    let mesh = primitives::sphere_mesh(0.05, 16).unwrap();
    let pts = sample_surface(&mesh, 3000, 2).points_f32();
    let queries = sample_surface(&mesh, 50, 9).points_f32();
    let k = 8;
    let got = knn(&pts, &queries, k).unwrap();
    for (qi, q) in queries.iter().enumerate() {
        let mut d: Vec<(f32, usize)> = pts
            .iter()
            .enumerate()
            .map(|(i, p)| ((0..3).map(|a| (p[a] - q[a]).powi(2)).sum(), i))
            .collect();
        d.sort_by(|a, b| a.0.total_cmp(&b.0));
        let want: Vec<f32> = d[..k].iter().map(|x| x.0).collect();
        let have: Vec<f32> = got[qi * k..(qi + 1) * k]
            .iter()
            .map(|&i| (0..3).map(|a| (pts[i][a] - q[a]).powi(2)).sum())
            .collect();
        for (w, h) in want.iter().zip(&have) {
            assert!((w - h).abs() <= 1e-9, "{want:?} vs {have:?}");
        }
    }
    assert!(knn(&pts, &queries, 0).is_err());
    assert!(knn(&pts, &queries, 3001).is_err());
    assert!(knn(&[[f32::NAN, 0.0, 0.0]], &queries, 1).is_err());
}
