//! The HTML viewer page: self-contained, its embedded JSON parses and holds the geometry and poses.

use geom::vec3::{norm, sub};
use hand::HandModel;
use viz::{
    orbit_direction, read_viewer_data, viewer_html, Camera, GraspInfo, ViewerGrasp,
    LINK_TRIANGLE_BUDGET, OBJECT_TRIANGLE_BUDGET, VIEWER_FORMAT,
};

fn object() -> geom::Mesh {
    geom::primitives::sphere_mesh(0.04, 48).expect("sphere")
}

fn grasps(hand: &HandModel, n: usize) -> Vec<ViewerGrasp> {
    (0..n)
        .map(|i| {
            let a = i as f64 * 0.7;
            let mut g = vec![0.1 * a.cos(), 0.1 * a.sin(), 0.02];
            g.extend(hand::matrix_to_rot6d(&hand::pose::axis_angle(
                [0.0, 0.0, 1.0],
                a,
            )));
            g.extend(hand.limits().midpoint());
            ViewerGrasp {
                index: 10 + i,
                values: g,
                info: (i % 2 == 0).then_some(GraspInfo {
                    success: Some(i % 4 == 0),
                    penetration_mm: Some(1.25),
                    contacts: Some(4),
                    error: None,
                }),
            }
        })
        .collect()
}

#[test]
fn the_page_is_offline_and_its_json_holds_the_geometry() {
    let hand = HandModel::shadowhand().expect("hand");
    let object = object();
    let gs = grasps(&hand, 3);
    let page = viewer_html("sphere <test> & co", &object, &hand, &gs).expect("page");
    // no network: nothing is loaded from elsewhere
    for needle in ["http://", "https://", "<script src", "<link", "import("] {
        assert!(!page.contains(needle), "page contains {needle:?}");
    }
    assert!(page.contains("<title>sphere &lt;test&gt; &amp; co</title>"));
    let data = read_viewer_data(&page).expect("embedded JSON parses");
    assert_eq!(data.format, VIEWER_FORMAT);
    assert_eq!(data.title, "sphere <test> & co");
    // the object: all its triangles (under budget), vertices within half a step of the mesh's
    assert!(object.triangles().len() <= OBJECT_TRIANGLE_BUDGET);
    assert_eq!(data.object.triangles.len(), 3 * object.triangles().len());
    let decoded = data.object.decoded();
    for (a, b) in object.vertices().iter().zip(&decoded) {
        assert!(norm(sub(*a, *b)) <= data.object.step, "{a:?} {b:?}");
    }
    // the hand: one mesh per link with geometry, each within budget, one pose per link per grasp
    assert_eq!(data.hand.len(), 25);
    assert!(data
        .hand
        .iter()
        .all(|l| l.mesh.triangles.len() / 3 <= LINK_TRIANGLE_BUDGET));
    assert_eq!(data.grasps.len(), 3);
    assert_eq!(data.grasps[1].index, 11);
    assert_eq!(
        data.grasps[0].info.as_ref().and_then(|i| i.success),
        Some(true)
    );
    assert!(data.grasps[1].info.is_none());
    for (entry, g) in data.grasps.iter().zip(&gs) {
        assert_eq!(entry.poses.len(), data.hand.len());
        let fk = hand.link_poses(&g.values).expect("fk");
        for (pose, link) in entry.poses.iter().zip(&data.hand) {
            let p = &fk[link.link];
            for k in 0..3 {
                assert!((pose[9 + k] - p.translation[k]).abs() <= 5e-6);
                for j in 0..3 {
                    assert!((pose[3 * k + j] - p.rotation[k][j]).abs() <= 5e-6);
                }
            }
        }
        // the initial view sees the object and every posed link vertex within reach of it
        let c = &entry.camera;
        let eye = geom::vec3::add(
            c.target,
            geom::vec3::scale(orbit_direction(c.view[0], c.view[1]), c.distance),
        );
        let cam = Camera::look_at(eye, c.target, [0.0, 0.0, 1.0], data.fov_y_deg).expect("camera");
        let (w, h) = (1600, 1000);
        assert_eq!(data.viewer_aspect, 1.6);
        let object_box = object.bounds();
        let mut seen = object.vertices().to_vec();
        for link in &data.hand {
            let p = &fk[link.link];
            seen.extend(
                link.mesh
                    .decoded()
                    .into_iter()
                    .map(|v| p.apply(v))
                    .filter(|w| object_box.distance_squared(*w) < 0.09 * 0.09),
            );
        }
        for p in seen {
            let q = cam.project(p, w, h).expect("in front");
            assert!(
                q.x > 0.0 && q.x < w as f64 && q.y > 0.0 && q.y < h as f64,
                "{p:?} at {q:?}"
            );
        }
    }
}

#[test]
fn a_large_object_is_simplified_and_64_grasps_stay_small() {
    let hand = HandModel::shadowhand().expect("hand");
    let big = geom::primitives::sphere_mesh(0.05, 256).expect("sphere");
    assert!(big.triangles().len() > OBJECT_TRIANGLE_BUDGET);
    let page = viewer_html("big", &big, &hand, &grasps(&hand, 64)).expect("page");
    let data = read_viewer_data(&page).expect("parses");
    let t = data.object.triangles.len() / 3;
    assert!(
        t <= OBJECT_TRIANGLE_BUDGET && t > OBJECT_TRIANGLE_BUDGET / 3,
        "{t}"
    );
    assert!(page.len() < 5_000_000, "{} bytes", page.len());
}

#[test]
fn script_breaking_names_cannot_escape_the_data_element() {
    let hand = HandModel::shadowhand().expect("hand");
    let object = geom::primitives::box_mesh([0.02; 3]).expect("box");
    let page =
        viewer_html("</script><script>alert(1)</script>", &object, &hand, &[]).expect("page");
    assert_eq!(
        page.matches("</script>").count(),
        2,
        "only the page's own two"
    );
    let data = read_viewer_data(&page).expect("parses");
    assert!(data.grasps.is_empty());
    assert_eq!(data.title, "</script><script>alert(1)</script>");
}

#[test]
fn a_bad_grasp_is_named_by_its_file_index() {
    let hand = HandModel::shadowhand().expect("hand");
    let mut gs = grasps(&hand, 3);
    gs[2].values[4] = f64::INFINITY;
    let err = viewer_html("x", &object(), &hand, &gs).expect_err("inf");
    assert!(err.to_string().starts_with("grasp 12: "), "{err}");
}
