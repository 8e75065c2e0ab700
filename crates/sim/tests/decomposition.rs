//! The convex decomposition of the MultiDex objects that the polyhedron-volume check used to refuse
//! (see `sim::object`): parts whose parry polyhedron merged near-coplanar hull triangles into
//! non-planar, non-simple faces (now repaired), and an open mesh whose VHACD parts were a shell (now
//! closed before the voxelisation). The MultiDex test reads `../shared/data` and skips without it.

use rapier3d::math::Vector;
use rapier3d::parry::transformation::convex_hull;
use rapier3d::prelude::SharedShape;
use sim::object::{ConvexDecomposition, HULL_VOLUME_TOLERANCE};

/// The eight training objects that the volume check refused: five scanned boxes, the pitcher (a
/// slender handle part), the toothpaste (a 1.7 mm sliver) and the piggy bank (an open mesh).
const REFUSED: [&str; 8] = [
    "contactdb+piggy_bank",
    "contactdb+toothpaste",
    "ycb+cracker_box",
    "ycb+gelatin_box",
    "ycb+pitcher_base",
    "ycb+pudding_box",
    "ycb+sponge",
    "ycb+wood_block",
];

fn hull_volume(points: &[Vector]) -> f64 {
    let (v, t) = convex_hull(points);
    t.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| v[i as usize].as_dvec3());
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

#[test]
fn the_objects_the_volume_check_refused_now_decompose() {
    let Some(data) = geom::shared_data_dir() else {
        eprintln!("skipped: ../shared not found");
        return;
    };
    for name in REFUSED {
        let (dataset, object) = name.split_once('+').unwrap();
        let path = data
            .join("multidex/objects")
            .join(dataset)
            .join(object)
            .join(format!("{object}.stl"));
        let mesh = geom::load_mesh(&path).unwrap();
        let decomposition = ConvexDecomposition::compute(&mesh).unwrap_or_else(|e| panic!("{e}"));
        let mut total = 0.0;
        for (k, part) in decomposition.parts.iter().enumerate() {
            let points: Vec<Vector> = part.iter().map(|q| Vector::new(q[0], q[1], q[2])).collect();
            let hull = hull_volume(&points);
            let polyhedron = SharedShape::convex_hull(&points)
                .unwrap()
                .mass_properties(1.0)
                .mass() as f64;
            assert!(
                (polyhedron - hull).abs() <= HULL_VOLUME_TOLERANCE * hull,
                "{name} part {k}: polyhedron {polyhedron:.4e} m^3, hull {hull:.4e} m^3"
            );
            total += polyhedron;
        }
        // The collision model is the object, not a shell or a fragment of it: the parts (which
        // overlap a little) hold about the mesh's volume (0.99-1.06 here; the piggy bank's leaked
        // shell held 0.19).
        let volume = mesh.volume().abs();
        let ratio = total / volume;
        eprintln!(
            "TMP {name} ratio {ratio:.4} parts {}",
            decomposition.parts.len()
        );
        assert!(
            (0.95..1.15).contains(&ratio),
            "{name}: parts hold {total:.4e} m^3, the mesh {volume:.4e} m^3"
        );
        let shape = decomposition.shape().unwrap();
        let mass = shape.mass_properties(1.0).mass() as f64;
        assert!(
            (mass - total).abs() <= 1e-6 * total,
            "{name}: {mass} vs {total}"
        );
    }
}

/// A 4 cm cube without its top face: `geom::primitives::box_mesh` less the two +z triangles.
fn open_box() -> geom::Mesh {
    let closed = geom::primitives::box_mesh([0.02; 3]).unwrap();
    let v = closed.vertices();
    let t = closed
        .triangles()
        .iter()
        .filter(|tri| !tri.iter().all(|&k| v[k as usize][2] > 0.0))
        .copied()
        .collect();
    geom::Mesh::new("open box", v.to_vec(), t).unwrap()
}

#[test]
fn an_open_mesh_is_closed_before_vhacd_so_its_parts_are_solid() {
    let mesh = open_box();
    assert_eq!(mesh.watertightness().boundary_edges, 4);
    let decomposition = ConvexDecomposition::compute(&mesh).unwrap();
    let mass = decomposition.shape().unwrap().mass_properties(1.0).mass() as f64;
    let cube = 0.04f64.powi(3);
    assert!(
        (mass - cube).abs() < 0.05 * cube,
        "{} parts hold {mass:.4e} m^3 of the {cube:.4e} m^3 box",
        decomposition.parts.len()
    );
}
