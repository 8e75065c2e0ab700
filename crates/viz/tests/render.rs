//! The software renderer against analytic expectations: projected areas, depth order, shading.

use viz::{render, Camera, Image, RenderOptions, Scene, SceneMesh};

const RED: [u8; 3] = [220, 30, 30];
const BLUE: [u8; 3] = [30, 60, 220];

fn options(width: u32, height: u32, supersample: u32) -> RenderOptions {
    RenderOptions {
        width,
        height,
        supersample,
        background: [255, 255, 255],
        ambient: 0.3,
    }
}

/// Whether `p` is `k · base` for some `k` in `[ambient, 1]` (within rounding).
fn is_shade_of(p: [u8; 4], base: [u8; 3], ambient: f64) -> bool {
    let b = base.map(f64::from);
    let bb: f64 = b.iter().map(|x| x * x).sum();
    let q = [p[0], p[1], p[2]].map(f64::from);
    let k = (q[0] * b[0] + q[1] * b[1] + q[2] * b[2]) / bb;
    let residual: f64 = (0..3)
        .map(|i| (q[i] - k * b[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    k >= ambient - 0.01 && k <= 1.01 && residual < 2.0
}

/// Pixels that are shades of `base`.
fn count_shades_of(img: &Image, base: [u8; 3], ambient: f64) -> usize {
    img.pixels()
        .iter()
        .filter(|p| is_shade_of(**p, base, ambient))
        .count()
}

fn quad(name: &str, y: f64, half: f64, colour: [u8; 3]) -> SceneMesh {
    SceneMesh::new(
        name,
        vec![
            [-half, y, -half],
            [half, y, -half],
            [half, y, half],
            [-half, y, half],
        ],
        vec![[0, 1, 2], [0, 2, 3]],
        colour,
    )
    .expect("quad")
}

#[test]
fn a_unit_cube_seen_face_on_covers_its_projected_square() {
    let cube = geom::primitives::box_mesh([0.5; 3]).expect("cube");
    let mut scene = Scene::new();
    scene.push(SceneMesh::from_mesh(&cube, RED));
    let d = 4.0;
    let cam = Camera::look_at([0.0, -d, 0.0], [0.0; 3], [0.0, 0.0, 1.0], 30.0).expect("camera");
    let opts = options(400, 300, 1);
    let img = render(&scene, &cam, &opts).expect("render");
    // the front face (distance d - 0.5) hides the rest: a square of side f / (d - 0.5) pixels
    let side = cam.focal_length(300) / (d - 0.5);
    let expected = side * side;
    let covered = img.pixels().iter().filter(|p| p[..3] != [255; 3]).count() as f64;
    assert!(
        (covered - expected).abs() / expected < 0.02,
        "covered {covered}, expected {expected:.0}"
    );
    // the cube is centred: its covered box is symmetric about the image centre
    let xs: Vec<u32> = (0..400)
        .filter(|&x| (0..300).any(|y| img.pixel(x, y)[..3] != [255; 3]))
        .collect();
    let (lo, hi) = (xs[0] as f64, *xs.last().expect("some") as f64 + 1.0);
    assert!(((lo + hi) / 2.0 - 200.0).abs() <= 1.0, "{lo} {hi}");
    // every covered pixel is a shade of the cube's colour
    assert_eq!(count_shades_of(&img, RED, 0.3) as f64, covered);
}

#[test]
fn a_near_red_quad_hides_a_far_blue_one_in_either_drawing_order() {
    let cam = Camera::look_at([0.0, -3.0, 0.0], [0.0; 3], [0.0, 0.0, 1.0], 40.0).expect("camera");
    let near = quad("near", -0.5, 0.3, RED);
    let far = quad("far", 0.5, 0.6, BLUE);
    for order in [[&near, &far], [&far, &near]] {
        let mut scene = Scene::new();
        for m in order {
            scene.push(m.clone());
        }
        let img = render(&scene, &cam, &options(200, 200, 1)).expect("render");
        // centre: red wins; corner region of the larger far quad: blue shows
        let c = img.pixel(100, 100);
        assert!(is_shade_of(c, RED, 0.3), "centre pixel {c:?}");
        let reds = count_shades_of(&img, RED, 0.3);
        let blues = count_shades_of(&img, BLUE, 0.3);
        assert!(reds > 1000 && blues > 1000, "red {reds} blue {blues}");
        // the red quad's square is fully red: no blue pixel inside it
        let half = (cam.focal_length(200) * 0.3 / 2.5) as u32 - 2;
        for y in 100 - half..100 + half {
            for x in 100 - half..100 + half {
                assert_eq!(img.pixel(x, y), c, "({x}, {y})");
            }
        }
    }
}

#[test]
fn a_sphere_from_an_orbit_camera_is_not_blank_and_is_shaded() {
    let sphere = geom::primitives::sphere_mesh(0.04, 48).expect("sphere");
    let mut scene = Scene::new();
    scene.push(SceneMesh::from_mesh(&sphere, BLUE));
    let bounds = scene.bounds().expect("bounds");
    let opts = options(160, 120, 2);
    let cam = Camera::orbit(&bounds, 30.0, 20.0, 30.0, opts.aspect()).expect("camera");
    let img = render(&scene, &cam, &opts).expect("render");
    let lit: Vec<[u8; 4]> = img
        .pixels()
        .iter()
        .copied()
        .filter(|p| p[..3] != [255; 3])
        .collect();
    // a sphere framed by its bounding box's sphere: radius r / (sqrt(3) r) of the frame, roughly
    assert!(lit.len() > 2000, "{}", lit.len());
    let blue: Vec<u8> = lit.iter().map(|p| p[2]).collect();
    let (lo, hi) = (
        blue.iter().min().expect("px"),
        blue.iter().max().expect("px"),
    );
    assert!(*hi as f64 - *lo as f64 > 60.0, "shading range {lo}..{hi}");
}

#[test]
fn supersampling_blends_edges_and_keeps_the_area() {
    let cam = Camera::look_at([0.0, -3.0, 0.0], [0.0; 3], [0.0, 0.0, 1.0], 40.0).expect("camera");
    let mut scene = Scene::new();
    // a tilted triangle: its edges cross pixels at all fractions
    scene.push(
        SceneMesh::new(
            "tri",
            vec![[-0.7, 0.0, -0.5], [0.6, 0.0, -0.3], [0.1, 0.0, 0.65]],
            vec![[0, 1, 2]],
            [0, 0, 0],
        )
        .expect("tri"),
    );
    let mut o = options(120, 120, 1);
    o.ambient = 1.0;
    let hard = render(&scene, &cam, &o).expect("render");
    o.supersample = 4;
    let soft = render(&scene, &cam, &o).expect("render");
    let grey = |img: &Image| {
        img.pixels()
            .iter()
            .filter(|p| p[0] > 0 && p[0] < 255)
            .count()
    };
    assert_eq!(grey(&hard), 0);
    assert!(grey(&soft) > 50, "{}", grey(&soft));
    let coverage = |img: &Image| {
        img.pixels()
            .iter()
            .map(|p| 1.0 - p[0] as f64 / 255.0)
            .sum::<f64>()
    };
    let (a, b) = (coverage(&hard), coverage(&soft));
    assert!((a - b).abs() / a < 0.03, "{a} {b}");
}

#[test]
fn bad_render_options_are_refused() {
    let cam = Camera::look_at([0.0, -3.0, 0.0], [0.0; 3], [0.0, 0.0, 1.0], 40.0).expect("camera");
    let scene = Scene::new();
    for o in [options(0, 10, 1), options(10, 10, 0), options(10, 10, 9)] {
        assert!(render(&scene, &cam, &o).is_err());
    }
    let mut o = options(10, 10, 1);
    o.ambient = 1.5;
    assert!(render(&scene, &cam, &o).is_err());
    assert!(SceneMesh::new("bad", vec![[0.0; 3]], vec![[0, 0, 1]], RED).is_err());
    let err = SceneMesh::new("nan", vec![[f64::NAN, 0.0, 0.0]], vec![], RED).expect_err("nan");
    assert!(err.to_string().contains("vertex 0 is not finite"), "{err}");
}
