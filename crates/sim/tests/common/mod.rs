//! A hand-made pinch: the ShadowHand's index and thumb tips on either side of a small box; the
//! free-object calibration's box and its expected motion.

#![allow(dead_code)]

use geom::vec3::{normalize, scale, sub, Vec3};
use hand::HandModel;
use sim::object::{DecompositionCache, ObjectModel};

/// Joint angles (by name) of the pinch pose; the rest are 0.
pub const PINCH: [(&str, f64); 6] = [
    ("FFJ3", 1.2),
    ("FFJ2", 0.0),
    ("FFJ1", 0.5),
    ("THJ5", 0.2),
    ("THJ4", 1.1),
    ("THJ1", 0.3),
];

/// Box half extents across the pinch (y, z), m.
///
/// A two-tip pinch of a box is a marginal grasp under the protocol's squeeze, which drives every
/// joint upstream of a contact 0.5 rad past it: whether the closing tips hold the box or squeeze it
/// out changes with a 0.1 mm shift of the hand. Over 24 poses (FFJ3 1.2 / 1.4, FFJ1 0 / 0.2 / 0.5,
/// THJ4 1.1 / 1.25, THJ1 0 / 0.3), half extents of 15 and 21 mm and gaps of 1 and 1.5 mm, each tried
/// at the eight root shifts of [`jittered`], most settings held 0 to 4 of 8; this one (with [`PINCH`]
/// and [`GAP`]) held 7, and its neighbours at a 15 mm half extent or a 1 mm gap 6 and 5. The tests that need a held pinch ask for a majority of those eight.
pub const BOX_SIDE: f64 = 0.021;
/// Gap (m) between the box and each distal link's surface samples before the squeeze.
pub const GAP: f64 = 0.0015;

/// `grasp` with its root shifted by at most 0.7 mm across eight fixed offsets, `k = 0..8`.
pub fn jittered(grasp: &[f64], k: usize) -> Vec<f64> {
    let mut g = grasp.to_vec();
    g[0] += 0.0002 * (k as f64 - 3.5);
    g[1] += 0.00013 * ((k * 3 % 8) as f64 - 3.5);
    g
}

/// A rotation (row-major) taking `u` to +x.
fn rotation_to_x(u: Vec3) -> [[f64; 3]; 3] {
    let helper = if u[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let v = normalize(geom::vec3::cross(helper, u));
    let w = geom::vec3::cross(u, v);
    [u, v, w]
}

/// The pinch grasp and its box: the hand placed so that the midpoint of the two distal pads is the
/// object origin and the pad-to-pad line is +x; the box's x half extent leaves `gap` (m) between the
/// box and the nearest surface point of each distal link.
pub fn pinch(hand: &HandModel, gap: f64) -> (Vec<f64>, ObjectModel) {
    pinch_with(hand, gap, BOX_SIDE, &PINCH)
}

/// [`pinch`] with a chosen box side and pose.
pub fn pinch_with(
    hand: &HandModel,
    gap: f64,
    side: f64,
    pose: &[(&str, f64)],
) -> (Vec<f64>, ObjectModel) {
    let names = hand.joint_names();
    let mut g = vec![0.0; hand.grasp_dim()];
    g[3] = 1.0;
    g[7] = 1.0;
    for &(n, v) in pose {
        g[9 + names.iter().position(|x| *x == n).unwrap()] = v;
    }
    let poses = hand.link_poses(&g).unwrap();
    let ff = hand.link_index("ffdistal").unwrap();
    let th = hand.link_index("thdistal").unwrap();
    let pad = [0.0, -0.002, 0.02];
    let (a, b) = (poses[ff].apply(pad), poses[th].apply(pad));
    let u = normalize(sub(b, a));
    let centre = scale(geom::vec3::add(a, b), 0.5);
    let r = rotation_to_x(u);
    // root pose in the object frame: x_obj = R x_hand + t with t = -R centre
    let rc = [0, 1, 2].map(|i| geom::vec3::dot(r[i], centre));
    g[0..3].copy_from_slice(&[-rc[0], -rc[1], -rc[2]]);
    g[3..6].copy_from_slice(&[r[0][0], r[1][0], r[2][0]]);
    g[6..9].copy_from_slice(&[r[0][1], r[1][1], r[2][1]]);
    // the distal surface points' extent along x decides the box length
    let placed = hand.link_poses(&g).unwrap();
    let surface = hand.surface();
    let mut inner = f64::INFINITY;
    for (p, _) in surface.points.iter().zip(&surface.normals) {
        if p.link == ff || p.link == th {
            let x = placed[p.link].apply(p.local);
            if x[1].abs() < side && x[2].abs() < side {
                inner = inner.min(x[0].abs());
            }
        }
    }
    let half = inner - gap;
    let mesh = geom::primitives::box_mesh([half, side, side]).unwrap();
    let object = ObjectModel::new("pinch-box", mesh, &DecompositionCache::in_memory()).unwrap();
    (g, object)
}

/// The calibration's object: a 5 x 6 x 7 cm box.
pub fn box_object() -> ObjectModel {
    let mesh = geom::primitives::box_mesh([0.025, 0.03, 0.035]).unwrap();
    ObjectModel::new("box", mesh, &DecompositionCache::in_memory()).unwrap()
}

/// PhysX's discretisation, `v <- (v + a dt) max(0, 1 - c dt)` then `x += v dt`, summed in f64.
pub fn physx_free_motion(a: f64, c: f64, dt: f64, steps: usize) -> f64 {
    let (mut v, mut x) = (0.0, 0.0);
    for _ in 0..steps {
        v = (v + a * dt) * (1.0 - c * dt).max(0.0);
        x += v * dt;
    }
    x
}
