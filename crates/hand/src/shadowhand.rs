//! The built-in ShadowHand: the MultiDex kinematics (sr_grasp_description `shadowhand.urdf`, 24 revolute
//! joints, 5 fixed tip frames) written out as this project's own table, with the URDF's primitive
//! collision shapes and a project-made visual approximation (boxes, capsules, ellipsoids sized from the
//! meshes' bounding boxes). Needs no files: `HandModel::shadowhand()` works anywhere.
//!
//! Conventions: root link `forearm`; `T_child = T_parent · [Rz Ry Rx(rpy) | xyz] · Rot(axis, q)`;
//! joint order depth-first (WRJ2, WRJ1, FF4..1, MF4..1, RF4..1, LF5..1, TH5..1).

// The numbers are the URDF's own literals, written as they appear there so that the table and the
// parsed file give bit-identical f64 values (hence no `FRAC_PI_2` etc.).
#![allow(clippy::approx_constant, clippy::excessive_precision)]

use geom::vec3::Vec3;

use crate::error::Result;
use crate::geometry::{LinkGeometry, Shape};
use crate::hand_model::{HandModel, HandOptions};
use crate::kinematics::KinematicTree;
use crate::pose::Pose;
use crate::urdf::{JointKind, Urdf, UrdfJoint, UrdfLink};

/// One joint: name, parent, child, origin xyz, origin rpy, axis (`None`: fixed), limits.
type JointRow = (
    &'static str,
    &'static str,
    &'static str,
    Vec3,
    Vec3,
    Option<Vec3>,
    (f64, f64),
);

const FINGER_FLEX: (f64, f64) = (0.0, 1.57079632679);
const KNUCKLE: (f64, f64) = (-0.43633231299858238, 0.43633231299858238);
const X: Option<Vec3> = Some([1.0, 0.0, 0.0]);
const Z0: Vec3 = [0.0; 3];
const FIXED: (f64, f64) = (0.0, 0.0);

/// The joint table in URDF file order (depth-first already).
const JOINTS: [JointRow; 29] = [
    (
        "WRJ2",
        "forearm",
        "wrist",
        [0.0, -0.010, 0.213],
        Z0,
        Some([0.0, 1.0, 0.0]),
        (-0.52359877559829882, 0.17453292519943295),
    ),
    (
        "WRJ1",
        "wrist",
        "palm",
        [0.0, 0.0, 0.034],
        Z0,
        X,
        (-0.78539816339744828, 0.6108652381980153),
    ),
    (
        "FFJ4",
        "palm",
        "ffknuckle",
        [0.033, 0.0, 0.095],
        Z0,
        Some([0.0, -1.0, 0.0]),
        KNUCKLE,
    ),
    ("FFJ3", "ffknuckle", "ffproximal", Z0, Z0, X, FINGER_FLEX),
    (
        "FFJ2",
        "ffproximal",
        "ffmiddle",
        [0.0, 0.0, 0.045],
        Z0,
        X,
        FINGER_FLEX,
    ),
    (
        "FFJ1",
        "ffmiddle",
        "ffdistal",
        [0.0, 0.0, 0.025],
        Z0,
        X,
        FINGER_FLEX,
    ),
    (
        "FFtip",
        "ffdistal",
        "fftip",
        [0.0, 0.0, 0.026],
        Z0,
        None,
        FIXED,
    ),
    (
        "MFJ4",
        "palm",
        "mfknuckle",
        [0.011, 0.0, 0.099],
        Z0,
        Some([0.0, -1.0, 0.0]),
        KNUCKLE,
    ),
    ("MFJ3", "mfknuckle", "mfproximal", Z0, Z0, X, FINGER_FLEX),
    (
        "MFJ2",
        "mfproximal",
        "mfmiddle",
        [0.0, 0.0, 0.045],
        Z0,
        X,
        FINGER_FLEX,
    ),
    (
        "MFJ1",
        "mfmiddle",
        "mfdistal",
        [0.0, 0.0, 0.025],
        Z0,
        X,
        FINGER_FLEX,
    ),
    (
        "MFtip",
        "mfdistal",
        "mftip",
        [0.0, 0.0, 0.026],
        Z0,
        None,
        FIXED,
    ),
    (
        "RFJ4",
        "palm",
        "rfknuckle",
        [-0.011, 0.0, 0.095],
        Z0,
        Some([0.0, 1.0, 0.0]),
        KNUCKLE,
    ),
    ("RFJ3", "rfknuckle", "rfproximal", Z0, Z0, X, FINGER_FLEX),
    (
        "RFJ2",
        "rfproximal",
        "rfmiddle",
        [0.0, 0.0, 0.045],
        Z0,
        X,
        FINGER_FLEX,
    ),
    (
        "RFJ1",
        "rfmiddle",
        "rfdistal",
        [0.0, 0.0, 0.025],
        Z0,
        X,
        FINGER_FLEX,
    ),
    (
        "RFtip",
        "rfdistal",
        "rftip",
        [0.0, 0.0, 0.026],
        Z0,
        None,
        FIXED,
    ),
    (
        "LFJ5",
        "palm",
        "lfmetacarpal",
        [-0.033, 0.0, 0.02071],
        Z0,
        Some([0.573576436, 0.0, 0.819152044]),
        (0.0, 0.69813170079773179),
    ),
    (
        "LFJ4",
        "lfmetacarpal",
        "lfknuckle",
        [0.0, 0.0, 0.06579],
        Z0,
        Some([0.0, 1.0, 0.0]),
        KNUCKLE,
    ),
    ("LFJ3", "lfknuckle", "lfproximal", Z0, Z0, X, FINGER_FLEX),
    (
        "LFJ2",
        "lfproximal",
        "lfmiddle",
        [0.0, 0.0, 0.045],
        Z0,
        X,
        FINGER_FLEX,
    ),
    (
        "LFJ1",
        "lfmiddle",
        "lfdistal",
        [0.0, 0.0, 0.025],
        Z0,
        X,
        FINGER_FLEX,
    ),
    (
        "LFtip",
        "lfdistal",
        "lftip",
        [0.0, 0.0, 0.026],
        Z0,
        None,
        FIXED,
    ),
    (
        "THJ5",
        "palm",
        "thbase",
        [0.034, -0.0085, 0.029],
        [0.0, 0.785398163397, 0.0],
        Some([0.0, 0.0, -1.0]),
        (-1.047, 1.047),
    ),
    ("THJ4", "thbase", "thproximal", Z0, Z0, X, (0.0, 1.309)),
    (
        "THJ3",
        "thproximal",
        "thhub",
        [0.0, 0.0, 0.038],
        Z0,
        X,
        (-0.2618, 0.2618),
    ),
    (
        "THJ2",
        "thhub",
        "thmiddle",
        Z0,
        Z0,
        Some([0.0, -1.0, 0.0]),
        (-0.5237, 0.5237),
    ),
    (
        "THJ1",
        "thmiddle",
        "thdistal",
        [0.0, 0.0, 0.032],
        [0.0, 0.0, -1.570796327],
        X,
        (0.0, 1.571),
    ),
    (
        "thtip",
        "thdistal",
        "thtip",
        [0.0, 0.0, 0.0275],
        Z0,
        None,
        FIXED,
    ),
];

const FINGERS: [&str; 4] = ["ff", "mf", "rf", "lf"];

/// The URDF's collision geometry per link: a shape at an origin offset (no rotation in this hand).
/// The distal links' collision meshes are replaced by the ellipsoids of [`visual_shape`].
fn collision_shape(link: &str) -> Option<(Shape, Vec3)> {
    let cuboid = |x: f64, y: f64, z: f64| Shape::Box {
        half_extents: [x / 2.0, y / 2.0, z / 2.0],
    };
    let finger = FINGERS
        .iter()
        .any(|f| link.starts_with(f))
        .then(|| &link[2..]);
    Some(match (link, finger) {
        ("forearm", _) => (
            Shape::Cylinder {
                radius: 0.06,
                length: 0.180,
            },
            [0.0, 0.0, 0.09],
        ),
        ("wrist", _) => (cuboid(0.02, 0.02, 0.02), Z0),
        ("palm", _) => (cuboid(0.05, 0.02, 0.07), [0.005, 0.0, 0.035]),
        ("lfmetacarpal", _) => (cuboid(0.008, 0.008, 0.03), [0.0, 0.0, 0.04]),
        (_, Some("knuckle")) => (cuboid(0.005, 0.005, 0.005), Z0),
        (_, Some("proximal")) => (cuboid(0.008, 0.008, 0.04), [0.0, 0.0, 0.025]),
        (_, Some("middle")) => (cuboid(0.008, 0.008, 0.015), [0.0, 0.0, 0.0125]),
        ("thbase", _) | ("thhub", _) => (cuboid(0.001, 0.001, 0.001), Z0),
        ("thproximal", _) => (cuboid(0.008, 0.008, 0.020), [0.0, 0.0, 0.019]),
        ("thmiddle", _) => (cuboid(0.008, 0.008, 0.015), [0.0, 0.0, 0.016]),
        _ => return visual_shape(link),
    })
}

/// The project's visual approximation per link, sized from the bounding boxes of the sr_grasp_description
/// meshes after GenDexGrasp's `(x, -z, y) · 0.1` conversion (../shared/data/reference/hand_table.md):
/// boxes for the forearm-wrist-palm block and the metacarpal, capsules for the phalanges, ellipsoids for
/// the finger tips. Returns the shape and its centre in the link frame.
fn visual_shape(link: &str) -> Option<(Shape, Vec3)> {
    let boxed = |lo: Vec3, hi: Vec3| {
        (
            Shape::Box {
                half_extents: [0, 1, 2].map(|k| (hi[k] - lo[k]) / 2.0),
            },
            [0, 1, 2].map(|k| (hi[k] + lo[k]) / 2.0),
        )
    };
    // a capsule along z spanning z_lo..z_hi with the given radius, centred at (0, y, .)
    let capsule = |radius: f64, y: f64, z_lo: f64, z_hi: f64| {
        (
            Shape::Capsule {
                radius,
                length: (z_hi - z_lo - 2.0 * radius).max(1e-4),
            },
            [0.0, y, (z_lo + z_hi) / 2.0],
        )
    };
    let ellipsoid = |lo: Vec3, hi: Vec3| {
        (
            Shape::Ellipsoid {
                radii: [0, 1, 2].map(|k| (hi[k] - lo[k]) / 2.0),
            },
            [0, 1, 2].map(|k| (hi[k] + lo[k]) / 2.0),
        )
    };
    let distal_ellipsoid = ellipsoid([-0.0095, -0.0095, 0.0080], [0.0095, 0.0051, 0.0320]);
    let f1 = ellipsoid([-0.0088, -0.0076, 0.0023], [0.0088, 0.0069, 0.0295]);
    Some(match link {
        "forearm" => (
            Shape::Cylinder {
                radius: 0.0675,
                length: 0.2280,
            },
            [0.0, 0.0, 0.1140],
        ),
        "wrist" => boxed([-0.0307, -0.0154, -0.0134], [0.0359, 0.0154, 0.0450]),
        "palm" => boxed([-0.0422, -0.0229, -0.0110], [0.0420, 0.0115, 0.1063]),
        "lfmetacarpal" => boxed([-0.0091, -0.0110, 0.0046], [0.0281, 0.0115, 0.0731]),
        "thbase" | "thhub" => boxed([-0.0005; 3], [0.0005; 3]),
        "thproximal" => capsule(0.0125, 0.0, -0.0117, 0.0492),
        "thmiddle" => capsule(0.0105, 0.0, -0.0106, 0.0410),
        "thdistal" => (distal_ellipsoid.0, [0.0, -0.0022 + 0.002, 0.020 + 0.0025]),
        "ffdistal" | "rfdistal" => distal_ellipsoid,
        "mfdistal" | "lfdistal" => f1,
        _ => match link.get(2..) {
            Some("knuckle") => boxed([-0.0060, -0.0090, -0.0085], [0.0060, 0.0085, 0.0095]),
            Some("proximal") => capsule(0.0095, -0.001, -0.0080, 0.0519),
            Some("middle") => capsule(0.0085, -0.0005, -0.0080, 0.0320),
            _ => return None,
        },
    })
}

/// The built-in ShadowHand's robot description (joints and links, no geometry), the same tree the
/// URDF describes.
pub fn shadowhand_urdf() -> Urdf {
    let mut links = vec![UrdfLink {
        name: "forearm".into(),
        visuals: vec![],
        collisions: vec![],
    }];
    let mut joints = Vec::with_capacity(JOINTS.len());
    for (name, parent, child, xyz, rpy, axis, limits) in JOINTS {
        links.push(UrdfLink {
            name: child.into(),
            visuals: vec![],
            collisions: vec![],
        });
        joints.push(UrdfJoint {
            name: name.into(),
            kind: if axis.is_some() {
                JointKind::Revolute
            } else {
                JointKind::Fixed
            },
            parent: parent.into(),
            child: child.into(),
            origin: Pose::from_xyz_rpy(xyz, rpy),
            axis: axis.map(geom::vec3::normalize).unwrap_or([1.0, 0.0, 0.0]),
            limits: axis.map(|_| limits),
        });
    }
    Urdf {
        name: "shadowhand".into(),
        links,
        joints,
        base_dir: None,
        source: "built-in ShadowHand".into(),
    }
}

impl HandModel {
    /// The built-in ShadowHand with default options (64 surface points on each of its 25 visual links).
    pub fn shadowhand() -> Result<HandModel> {
        Self::shadowhand_with(&HandOptions::default())
    }

    /// The built-in ShadowHand with the given options (`mesh_axes` is irrelevant: it has no meshes).
    pub fn shadowhand_with(options: &HandOptions) -> Result<HandModel> {
        let urdf = shadowhand_urdf();
        let tree = KinematicTree::from_urdf(&urdf)?;
        let place = |entry: Option<(Shape, Vec3)>| {
            entry
                .map(|(shape, centre)| {
                    vec![LinkGeometry {
                        origin: Pose {
                            rotation: crate::pose::IDENTITY,
                            translation: centre,
                        },
                        shape,
                    }]
                })
                .unwrap_or_default()
        };
        let visual = tree
            .links()
            .iter()
            .map(|l| place(visual_shape(&l.name)))
            .collect();
        let collision = tree
            .links()
            .iter()
            .map(|l| place(collision_shape(&l.name)))
            .collect();
        HandModel::assemble(urdf.name, tree, visual, collision, options)
    }
}
