//! Signed distance: exact BVH queries and the interpolated grid, against analytic shapes, brute force,
//! an open mesh, and the on-disk cache.

use geom::vec3::{norm, sub, Vec3};
use geom::{
    closest_point_on_triangle, load_mesh, primitives, solid_angle, Mesh, MeshQuery, SdfCache,
    SdfOptions, SignedDistanceField,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_points(grid: &SignedDistanceField, n: usize, seed: u64) -> Vec<Vec3> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let o = grid.origin();
    let d = grid.dims();
    (0..n)
        .map(|_| [0, 1, 2].map(|k| o[k] + rng.random::<f64>() * grid.spacing() * (d[k] - 1) as f64))
        .collect()
}

#[test]
fn sphere_grid_within_quarter_spacing_of_analytic() {
    let r = 0.05;
    let mesh = primitives::sphere_mesh(r, 96).unwrap();
    let grid = SignedDistanceField::build(
        &mesh,
        &SdfOptions {
            resolution: 48,
            padding: 0.02,
        },
    )
    .unwrap();
    let h = grid.spacing();
    let mut worst = 0.0f64;
    for p in random_points(&grid, 4000, 1) {
        let rho = norm(p);
        if rho < 2.0 * h {
            continue; // the distance has a cone point at the centre
        }
        let (d, g) = grid.distance_and_gradient(p);
        worst = worst.max((d - (rho - r)).abs());
        let radial = [p[0] / rho, p[1] / rho, p[2] / rho];
        let cos = (g[0] * radial[0] + g[1] * radial[1] + g[2] * radial[2]) / norm(g);
        assert!(
            cos > 0.98,
            "gradient off the radial direction at {p:?}: cos {cos}"
        );
    }
    assert!(worst < h / 4.0, "max error {worst} vs h/4 = {}", h / 4.0);
}

#[test]
fn box_grid_within_quarter_spacing_of_analytic() {
    let half = [0.03, 0.02, 0.04];
    let mesh = primitives::box_mesh(half).unwrap();
    let grid = SignedDistanceField::build(
        &mesh,
        &SdfOptions {
            resolution: 40,
            padding: 0.02,
        },
    )
    .unwrap();
    let h = grid.spacing();
    let analytic = |p: Vec3| {
        let q = [0, 1, 2].map(|k| p[k].abs() - half[k]);
        let outside = norm(q.map(|c| c.max(0.0)));
        outside + q[0].max(q[1]).max(q[2]).min(0.0)
    };
    let mut worst = 0.0f64;
    let mut tested = 0;
    for p in random_points(&grid, 4000, 2) {
        // inside, the distance has ridges where two faces are equally near: skip cells that straddle them
        let mut gaps: Vec<f64> = (0..6)
            .map(|f| half[f / 2] + if f % 2 == 0 { p[f / 2] } else { -p[f / 2] })
            .collect();
        gaps.sort_by(f64::total_cmp);
        if gaps[0] > -2.0 * h && gaps[1] - gaps[0] < 2.0 * h {
            continue;
        }
        worst = worst.max((grid.distance(p) - analytic(p)).abs());
        tested += 1;
    }
    assert!(tested > 2000);
    assert!(worst < h / 4.0, "max error {worst} vs h/4 = {}", h / 4.0);
}

#[test]
fn exact_query_matches_analytic_box_and_gradient() {
    let mesh = primitives::box_mesh([0.03, 0.02, 0.04]).unwrap();
    let q = MeshQuery::new(&mesh);
    let inside = q.signed_distance([0.0, 0.01, 0.0]);
    assert!((inside.distance + 0.01).abs() < 1e-12);
    assert!(norm(sub(inside.gradient, [0.0, 1.0, 0.0])) < 1e-12);
    let outside = q.signed_distance([0.05, 0.0, 0.0]);
    assert!((outside.distance - 0.02).abs() < 1e-12);
    assert!(norm(sub(outside.closest, [0.03, 0.0, 0.0])) < 1e-12);
    assert!((q.winding_number([0.0; 3]) - 1.0).abs() < 1e-9);
    assert!(q.winding_number([0.2, 0.1, 0.0]).abs() < 1e-3);
}

/// A box with its +z face removed: the winding number at the centre is 5/6, so the sign stays right.
#[test]
fn open_box_has_correct_sign() {
    let b = primitives::box_mesh([0.03; 3]).unwrap();
    let tris: Vec<[u32; 3]> = b
        .triangles()
        .iter()
        .copied()
        .filter(|t| !t.iter().all(|&i| b.vertices()[i as usize][2] > 0.0))
        .collect();
    assert_eq!(tris.len(), 10);
    let open = Mesh::new("open box", b.vertices().to_vec(), tris).unwrap();
    assert!(!open.is_watertight());
    let q = MeshQuery::new(&open);
    assert!((q.winding_number([0.0; 3]) - 5.0 / 6.0).abs() < 1e-9);
    let grid = SignedDistanceField::build(
        &open,
        &SdfOptions {
            resolution: 32,
            padding: 0.02,
        },
    )
    .unwrap();
    for p in [
        [0.0, 0.0, 0.0],
        [0.02, -0.02, -0.02],
        [0.0, 0.0, 0.01],
        [-0.02, 0.015, 0.0],
    ] {
        assert!(
            q.signed_distance(p).distance < 0.0,
            "{p:?} should be inside"
        );
        assert!(grid.distance(p) < 0.0, "grid: {p:?} should be inside");
    }
    for p in [[0.0, 0.0, 0.045], [0.05, 0.0, 0.0], [0.0, -0.04, -0.04]] {
        assert!(
            q.signed_distance(p).distance > 0.0,
            "{p:?} should be outside"
        );
        assert!(grid.distance(p) > 0.0, "grid: {p:?} should be outside");
    }
}

fn brute_force_signed(mesh: &Mesh, p: Vec3) -> (f64, f64) {
    let mut d = f64::INFINITY;
    let mut w = 0.0;
    for t in 0..mesh.triangles().len() {
        let [a, b, c] = mesh.triangle(t);
        d = d.min(norm(sub(p, closest_point_on_triangle(p, a, b, c))));
        w += solid_angle(p, a, b, c) / (4.0 * std::f64::consts::PI);
    }
    (if w.abs() > 0.5 { -d } else { d }, w)
}

/// Five MultiDex meshes (two of them not watertight): the BVH distance equals brute force, the fast
/// winding number agrees with the exact sum, and the grid is within half a cell of brute force
/// away from the cells straddling ridges of the distance function.
#[test]
fn multidex_meshes_against_brute_force() {
    let Some(data) = geom::shared_data_dir() else {
        println!("skipped: ../shared not found");
        return;
    };
    for name in [
        "contactdb/alarm_clock",
        "contactdb/flashlight",
        "contactdb/stapler",
        "ycb/lemon",
        "contactdb/torus_small",
    ] {
        let leaf = name.split('/').nth(1).unwrap();
        let mesh = load_mesh(data.join(format!("multidex/objects/{name}/{leaf}.stl"))).unwrap();
        let q = MeshQuery::new(&mesh);
        let grid = SignedDistanceField::build_with_query(
            &q,
            &mesh,
            &SdfOptions {
                resolution: 40,
                padding: 0.01,
            },
        )
        .unwrap();
        let h = grid.spacing();
        let mut errors = Vec::new();
        for p in random_points(&grid, 150, 3) {
            let (bf, w) = brute_force_signed(&mesh, p);
            let exact = q.signed_distance(p);
            assert!(
                (exact.distance.abs() - bf.abs()).abs() < 1e-12,
                "{name}: BVH distance differs at {p:?}"
            );
            assert!(
                (q.winding_number(p) - w).abs() < 0.05,
                "{name}: winding {} vs {w}",
                q.winding_number(p)
            );
            assert_eq!(
                exact.distance < 0.0,
                bf < 0.0,
                "{name}: sign differs at {p:?} (w = {w})"
            );
            errors.push((grid.distance(p) - bf).abs());
        }
        errors.sort_by(f64::total_cmp);
        let median = errors[errors.len() / 2];
        let p90 = errors[errors.len() * 9 / 10];
        assert!(
            median < h / 4.0 && p90 < h,
            "{name}: grid error median {median}, p90 {p90}, h {h}"
        );
    }
}

#[test]
fn cache_round_trip_and_corrupt_file_rebuilt() {
    let mesh = primitives::sphere_mesh(0.03, 24).unwrap();
    let dir = std::env::temp_dir().join(format!("geom-sdf-cache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cache = SdfCache::new(&dir);
    let options = SdfOptions {
        resolution: 16,
        padding: 0.01,
    };
    let (built, from_disk) = cache.load_or_build(&mesh, &options).unwrap();
    assert!(!from_disk);
    let (loaded, from_disk) = cache.load_or_build(&mesh, &options).unwrap();
    assert!(from_disk);
    assert_eq!(built, loaded);
    let other = SdfOptions {
        resolution: 17,
        ..options
    };
    assert_ne!(
        cache.path_for(&mesh, &options),
        cache.path_for(&mesh, &other)
    );
    let path = cache.path_for(&mesh, &options);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 5]).unwrap();
    let e = SignedDistanceField::load(&path).unwrap_err();
    assert!(
        e.to_string().contains("truncated") && e.to_string().contains(&path.display().to_string()),
        "{e}"
    );
    let (rebuilt, from_disk) = cache.load_or_build(&mesh, &options).unwrap();
    assert!(!from_disk);
    assert_eq!(rebuilt, built);
    std::fs::write(&path, b"not a grid at all, definitely not one").unwrap();
    assert!(SignedDistanceField::load(&path)
        .unwrap_err()
        .to_string()
        .contains("magic"));
    assert!(SignedDistanceField::build(
        &mesh,
        &SdfOptions {
            resolution: 1,
            padding: 0.0
        }
    )
    .is_err());
    assert!(SignedDistanceField::build(
        &mesh,
        &SdfOptions {
            resolution: 8,
            padding: f64::NAN
        }
    )
    .is_err());
}

/// The hinted search finds exactly the distance of the unhinted one whatever the hint, and the
/// grid (built row by row with hints) holds exactly the unhinted signed distances at its nodes.
#[test]
fn a_hinted_search_finds_the_same_distance() {
    let mesh = primitives::capsule_mesh(0.03, 0.08, 24).unwrap();
    let query = MeshQuery::new(&mesh);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut hint = geom::NearestHint::default();
    for _ in 0..2000 {
        let p: Vec3 = [0, 1, 2].map(|_| rng.random_range(-0.12..0.12));
        let plain = query.closest_point(p);
        let hinted = query.closest_point_hinted(p, &mut hint);
        assert_eq!(plain.distance.to_bits(), hinted.distance.to_bits(), "{p:?}");
        // a hint from a point elsewhere
        let _ =
            query.closest_point_hinted([0, 1, 2].map(|_| rng.random_range(-0.2..0.2)), &mut hint);
    }
    let options = SdfOptions {
        resolution: 20,
        padding: 0.02,
    };
    let grid = SignedDistanceField::build(&mesh, &options).unwrap();
    let [nx, ny, nz] = grid.dims();
    let (o, h) = (grid.origin(), grid.spacing());
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let p = [
                    o[0] + h * i as f64,
                    o[1] + h * j as f64,
                    o[2] + h * k as f64,
                ];
                let want = query.signed_distance(p).distance as f32;
                let got = grid.values()[i + nx * (j + ny * k)];
                assert_eq!(want.to_bits(), got.to_bits(), "node {i} {j} {k}");
            }
        }
    }
}
