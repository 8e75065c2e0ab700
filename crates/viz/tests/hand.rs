//! The hand posed by a grasp: its triangles sit where forward kinematics puts the links.

use geom::vec3::{norm, sub};
use geom::{Aabb, Mesh, MeshQuery};
use hand::pose::axis_angle;
use hand::{matrix_to_rot6d, HandModel};
use viz::{HandMeshes, HAND_COLOUR};

/// A grasp away from the identity: rotated root, translated, joints spread over their ranges.
fn grasp(hand: &HandModel) -> Vec<f64> {
    let r = axis_angle(geom::vec3::normalize([0.3, -0.5, 0.8]), 1.1);
    let mut g = vec![0.04, -0.12, 0.21];
    g.extend(matrix_to_rot6d(&r));
    let l = hand.limits();
    g.extend((0..hand.dof()).map(|i| {
        let f = 0.2 + 0.6 * ((i * 7) % 11) as f64 / 10.0;
        l.lower[i] + f * (l.upper[i] - l.lower[i])
    }));
    g
}

#[test]
fn posed_link_meshes_carry_the_links_surface_points() {
    let hand = HandModel::shadowhand().expect("hand");
    let g = grasp(&hand);
    let meshes = HandMeshes::new(&hand, None).expect("meshes");
    let poses = hand.link_poses(&g).expect("fk");
    let surface = hand.surface();
    let world = hand.transform_points(&g, &surface.points).expect("points");
    let mut checked = 0;
    for link in meshes.links() {
        let pose = &poses[link.link];
        let posed: Vec<[f64; 3]> = link.positions.iter().map(|&p| pose.apply(p)).collect();
        let mesh = Mesh::new(&link.name, posed, link.triangles.clone()).expect("mesh");
        let query = MeshQuery::new(&mesh);
        let mut b = mesh.bounds();
        b.grow(b.min.map(|v| v - 1e-9));
        b.grow(b.max.map(|v| v + 1e-9));
        for (lp, p) in surface.points.iter().zip(&world) {
            if lp.link != link.link {
                continue;
            }
            assert!(
                b.distance_squared(*p) == 0.0,
                "{}: {p:?} outside",
                link.name
            );
            let d = norm(sub(query.closest_point(*p).point, *p));
            assert!(
                d < 1e-9,
                "{}: surface point {d} m off the posed mesh",
                link.name
            );
            checked += 1;
        }
    }
    assert_eq!(checked, surface.points.len());
}

#[test]
fn the_whole_posed_hand_lies_within_the_bounds_fk_predicts() {
    let hand = HandModel::shadowhand().expect("hand");
    let g = grasp(&hand);
    let meshes = HandMeshes::new(&hand, None).expect("meshes");
    let poses = hand.link_poses(&g).expect("fk");
    // each link's vertices lie within its local radius of the link origin that FK gives
    let mut predicted = Aabb::empty();
    for link in meshes.links() {
        let r = link.positions.iter().map(|p| norm(*p)).fold(0.0, f64::max);
        let o = poses[link.link].translation;
        predicted.grow(o.map(|c| c - r));
        predicted.grow(o.map(|c| c + r));
    }
    let posed = meshes.posed(&hand, &g, 7, HAND_COLOUR).expect("posed");
    assert_eq!(posed.triangles().len(), meshes.triangle_count());
    for p in posed.positions() {
        assert!(predicted.distance_squared(*p) < 1e-18, "{p:?}");
    }
    // and the palm really moved with the root pose: its mesh is centred near FK's palm frame
    let palm = hand.link_index("palm").expect("palm");
    let link = meshes
        .links()
        .iter()
        .find(|l| l.link == palm)
        .expect("palm mesh");
    let centre = link
        .positions
        .iter()
        .fold([0.0; 3], |s, p| geom::vec3::add(s, poses[palm].apply(*p)));
    let centre = centre.map(|c| c / link.positions.len() as f64);
    assert!(norm(sub(centre, poses[palm].translation)) < 0.08);
}

#[test]
fn simplified_links_respect_the_budget() {
    let hand = HandModel::shadowhand().expect("hand");
    let full = HandMeshes::new(&hand, None).expect("meshes");
    let small = HandMeshes::new(&hand, Some(200)).expect("meshes");
    assert_eq!(full.links().len(), small.links().len());
    assert!(small.triangle_count() < full.triangle_count());
    for (a, b) in full.links().iter().zip(small.links()) {
        assert_eq!(a.link, b.link);
        assert!(
            b.triangles.len() <= a.triangles.len().min(200),
            "{}",
            b.name
        );
    }
}

#[test]
fn malformed_grasps_name_their_index() {
    let hand = HandModel::shadowhand().expect("hand");
    let meshes = HandMeshes::new(&hand, None).expect("meshes");
    let mut g = grasp(&hand);
    g[12] = f64::NAN;
    let err = meshes
        .posed(&hand, &g, 5, HAND_COLOUR)
        .expect_err("NaN grasp");
    let text = err.to_string();
    assert!(
        text.starts_with("grasp 5: ") && text.contains("non-finite"),
        "{text}"
    );
    let err = meshes
        .posed(&hand, &g[..20], 2, HAND_COLOUR)
        .expect_err("short grasp");
    assert!(err.to_string().starts_with("grasp 2: "), "{err}");
}
