//! The built-in hand's surface against the URDF's own meshes in ../shared (sr_grasp_description, read
//! with GenDexGrasp's `(x, -z, y) * 0.1` conversion): per link, after forward kinematics at several
//! poses, the largest distance between the two surfaces (both directions, over dense samples and every
//! vertex) is at most 1 mm on every link that touches objects. Prints the per-link table that
//! docs/hand.md quotes.

mod common;

use common::shared;
use geom::vec3::Vec3;
use geom::{sample_surface, Mesh, MeshQuery};
use hand::{HandModel, Pose};

/// Bound on touching links (m).
const TOUCHING_BOUND: f64 = 1e-3;

/// Surface samples per link and direction.
const SAMPLES: usize = 4000;

/// Links no grasp touches: the forearm starts 0.25 m behind the finger tips, behind the wrist.
const UNTOUCHED: [&str; 1] = ["forearm"];

/// A link's surface meshes placed at `pose`, merged.
fn placed(hand: &HandModel, l: usize, pose: &Pose) -> Option<Mesh> {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for g in hand.visual(l) {
        let m = g.to_link_mesh().unwrap();
        let base = vertices.len() as u32;
        vertices.extend(m.vertices().iter().map(|&v| pose.apply(v)));
        triangles.extend(m.triangles().iter().map(|t| t.map(|i| i + base)));
    }
    (!triangles.is_empty()).then(|| Mesh::new("link", vertices, triangles).unwrap())
}

/// Distances from samples and vertices of `from` to the surface of `to`, sorted.
fn distances(from: &Mesh, to: &Mesh, seed: u64) -> Vec<f64> {
    let query = MeshQuery::new(to);
    let samples = sample_surface(from, SAMPLES, seed);
    let mut d: Vec<f64> = samples
        .points
        .iter()
        .chain(from.vertices())
        .map(|&p: &Vec3| query.closest_point(p).distance)
        .collect();
    d.sort_by(f64::total_cmp);
    d
}

/// Grasps spread over the joint ranges (joint `j` of pose `k` at the fraction `(7j + 3k mod 10) / 10` of
/// its range), with roots away from the origin and turned.
fn poses(hand: &HandModel, n: usize) -> Vec<Vec<f64>> {
    let limits = hand.limits();
    (0..n)
        .map(|k| {
            let s = k as f64;
            let mut g = vec![0.3 - 0.2 * s, -0.1 + 0.4 * s, 0.05 * s];
            g.extend([0.6, -0.3 + 0.5 * s, 0.7, -0.2, 0.9 - 0.4 * s, 0.1]);
            for (j, (lo, hi)) in limits.lower.iter().zip(&limits.upper).enumerate() {
                let f = ((7 * j + 3 * k) % 10) as f64 / 10.0;
                g.push(lo + f * (hi - lo));
            }
            g
        })
        .collect()
}

#[test]
fn built_in_surface_matches_the_urdf_meshes_within_a_millimetre_where_hands_touch() {
    let Some(data) = shared() else { return };
    let built_in = HandModel::shadowhand().unwrap();
    let urdf = common::shared_urdf_hand(&data);
    let links = built_in.tree().links();
    assert_eq!(links, urdf.tree().links());
    let grasps = poses(&built_in, 3);
    // per link: largest deviation either way over every pose, and the 99th percentile
    let mut worst = vec![(0.0f64, 0.0f64, 0.0f64); links.len()];
    for (k, g) in grasps.iter().enumerate() {
        let (a, b) = (built_in.link_poses(g).unwrap(), urdf.link_poses(g).unwrap());
        for l in 0..links.len() {
            let (mine, theirs) = match (placed(&built_in, l, &a[l]), placed(&urdf, l, &b[l])) {
                (Some(m), Some(t)) => (m, t),
                (None, None) => continue,
                (m, t) => panic!(
                    "link {}: built-in surface {}, URDF surface {}",
                    links[l].name,
                    m.is_some(),
                    t.is_some()
                ),
            };
            let there = distances(&mine, &theirs, 2 * k as u64);
            let back = distances(&theirs, &mine, 2 * k as u64 + 1);
            let p99 = |d: &[f64]| d[(d.len() as f64 * 0.99) as usize];
            let w = &mut worst[l];
            w.0 = w.0.max(*there.last().unwrap());
            w.1 = w.1.max(*back.last().unwrap());
            w.2 = w.2.max(p99(&there).max(p99(&back)));
        }
    }
    println!("| link | touches objects | built-in -> URDF max (mm) | URDF -> built-in max (mm) | p99 either way (mm) |");
    println!("|---|---|---|---|---|");
    let mut failures = Vec::new();
    for (l, link) in links.iter().enumerate() {
        if built_in.visual(l).is_empty() {
            continue;
        }
        let touching = !UNTOUCHED.contains(&link.name.as_str());
        let (there, back, p99) = worst[l];
        println!(
            "| {} | {} | {:.3} | {:.3} | {:.3} |",
            link.name,
            if touching { "yes" } else { "no" },
            there * 1e3,
            back * 1e3,
            p99 * 1e3
        );
        if touching && there.max(back) > TOUCHING_BOUND {
            failures.push(format!("{} {:.3} mm", link.name, there.max(back) * 1e3));
        }
    }
    assert!(failures.is_empty(), "deviations above 1 mm: {failures:?}");
}

/// The distal links collide with their surface meshes, as the URDF's do: the same hull within 1 mm.
#[test]
fn distal_collision_meshes_are_the_urdf_ones() {
    let Some(data) = shared() else { return };
    let built_in = HandModel::shadowhand().unwrap();
    let urdf = common::shared_urdf_hand(&data);
    for (l, link) in built_in.tree().links().iter().enumerate() {
        let is_mesh = |h: &HandModel| {
            h.collision(l)
                .iter()
                .any(|g| matches!(g.shape, hand::Shape::Mesh { .. }))
        };
        assert_eq!(is_mesh(&built_in), is_mesh(&urdf), "link {}", link.name);
        if !is_mesh(&urdf) {
            continue;
        }
        let bounds = |h: &HandModel| {
            let m = h.collision(l)[0].to_link_mesh().unwrap();
            m.bounds()
        };
        let (a, b) = (bounds(&built_in), bounds(&urdf));
        for k in 0..3 {
            assert!(
                (a.min[k] - b.min[k]).abs() < 1e-3 && (a.max[k] - b.max[k]).abs() < 1e-3,
                "link {}: built-in {a:?}, URDF {b:?}",
                link.name
            );
        }
    }
}
