//! The built-in ShadowHand: the MultiDex kinematics (sr_grasp_description `shadowhand.urdf`, 24 revolute
//! joints, 5 fixed tip frames) written out as this project's own table, the URDF's collision shapes,
//! and the real hand's surface: Shadow's sr_description meshes as the `gymnasium-robotics` package
//! ships them (Apache-2.0), embedded in the crate and placed where the URDF puts its visual meshes.
//! They match the URDF's own meshes within 0.01 mm on every link that touches objects
//! (`tests/surface.rs`, docs/hand.md). Needs no files: `HandModel::shadowhand()` works anywhere.
//!
//! Conventions: root link `forearm`; `T_child = T_parent · [Rz Ry Rx(rpy) | xyz] · Rot(axis, q)`;
//! joint order depth-first (WRJ2, WRJ1, FF4..1, MF4..1, RF4..1, LF5..1, TH5..1).

// The numbers are the URDF's own literals, written as they appear there so that the table and the
// parsed file give bit-identical f64 values (hence no `FRAC_PI_2` etc.).
#![allow(clippy::approx_constant, clippy::excessive_precision)]

use std::collections::HashMap;
use std::sync::{Arc, OnceLock};

use geom::vec3::Vec3;
use geom::{parse_stl, Mesh, MeshValidation};

use crate::error::{HandError, Result};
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

/// The surface meshes, in metres in the sr_description mesh frames, built by
/// `cargo run -p hand --example import_meshes` from the `gymnasium-robotics` package's ShadowHand
/// (Apache-2.0, `assets/shadowhand/LICENSE.md`).
const SURFACE_MESHES: [(&str, &[u8]); 11] = [
    (
        "forearm",
        include_bytes!("../assets/shadowhand/forearm.stl"),
    ),
    ("wrist", include_bytes!("../assets/shadowhand/wrist.stl")),
    ("palm", include_bytes!("../assets/shadowhand/palm.stl")),
    (
        "knuckle",
        include_bytes!("../assets/shadowhand/knuckle.stl"),
    ),
    ("F3", include_bytes!("../assets/shadowhand/F3.stl")),
    ("F2", include_bytes!("../assets/shadowhand/F2.stl")),
    ("F1", include_bytes!("../assets/shadowhand/F1.stl")),
    (
        "lfmetacarpal",
        include_bytes!("../assets/shadowhand/lfmetacarpal.stl"),
    ),
    ("TH3_z", include_bytes!("../assets/shadowhand/TH3_z.stl")),
    ("TH2_z", include_bytes!("../assets/shadowhand/TH2_z.stl")),
    (
        "distal_ellipsoid",
        include_bytes!("../assets/shadowhand/distal_ellipsoid.stl"),
    ),
];

/// A quarter turn, as the URDF writes it.
const QUARTER: f64 = 1.570796327;

/// Which surface mesh a link carries and where (origin xyz, rpy in the link frame): the URDF's visual
/// table, except two frames in which the package's files differ from sr_description's: its knuckle is
/// turned a quarter about x and its forearm (the electric one) a quarter about z.
fn surface_placement(link: &str) -> Option<(&'static str, Vec3, Vec3)> {
    let at = |mesh, xyz| Some((mesh, xyz, Z0));
    match link {
        "forearm" => Some(("forearm", Z0, [0.0, 0.0, QUARTER])),
        "wrist" => at("wrist", Z0),
        "palm" => at("palm", Z0),
        "lfmetacarpal" => at("lfmetacarpal", Z0),
        "thproximal" => at("TH3_z", Z0),
        "thmiddle" => at("TH2_z", Z0),
        "thdistal" => at("distal_ellipsoid", [0.0, 0.002, 0.0025]),
        "ffdistal" | "rfdistal" => at("distal_ellipsoid", Z0),
        "mfdistal" | "lfdistal" => at("F1", Z0),
        "lfknuckle" => Some(("knuckle", Z0, [-QUARTER, 0.0, 0.0])),
        _ => match link.get(2..) {
            Some("knuckle") => Some(("knuckle", [0.0, 0.0, 0.0005], [-QUARTER, 0.0, 0.0])),
            Some("proximal") => at("F3", Z0),
            Some("middle") => at("F2", Z0),
            _ => None,
        },
    }
}

/// The thumb's two connector links: the URDF's 1 mm cube, visual and collision.
fn is_thumb_connector(link: &str) -> bool {
    matches!(link, "thbase" | "thhub")
}

/// The embedded surface meshes, parsed once per process.
fn surface_meshes() -> Result<&'static HashMap<&'static str, Arc<Mesh>>> {
    static MESHES: OnceLock<std::result::Result<HashMap<&'static str, Arc<Mesh>>, String>> =
        OnceLock::new();
    MESHES
        .get_or_init(|| {
            SURFACE_MESHES
                .iter()
                .map(|(name, bytes)| {
                    parse_stl(
                        &format!("built-in {name}.stl"),
                        bytes,
                        &MeshValidation::default(),
                    )
                    .map(|m| (*name, Arc::new(m)))
                    .map_err(|e| e.to_string())
                })
                .collect()
        })
        .as_ref()
        .map_err(|message| HandError::Urdf {
            source_name: "built-in ShadowHand".into(),
            message: message.clone(),
        })
}

/// The link's surface geometry: its mesh where [`surface_placement`] gives one.
fn surface_geometry(link: &str) -> Result<Vec<LinkGeometry>> {
    if is_thumb_connector(link) {
        return Ok(vec![connector()]);
    }
    let Some((name, xyz, rpy)) = surface_placement(link) else {
        return Ok(Vec::new());
    };
    let mesh = surface_meshes()?
        .get(name)
        .cloned()
        .ok_or_else(|| HandError::Urdf {
            source_name: "built-in ShadowHand".into(),
            message: format!("link {link} names the missing surface mesh {name}"),
        })?;
    Ok(vec![LinkGeometry {
        origin: Pose::from_xyz_rpy(xyz, rpy),
        shape: Shape::Mesh {
            path: format!("assets/shadowhand/{name}.stl").into(),
            mesh,
        },
    }])
}

/// The thumb connectors' 1 mm cube.
fn connector() -> LinkGeometry {
    LinkGeometry {
        origin: Pose::IDENTITY,
        shape: Shape::Box {
            half_extents: [0.0005; 3],
        },
    }
}

/// The URDF's collision geometry per link: its boxes and cylinder (no rotation in this hand), and for
/// the distal links, which collide with their surface mesh, that mesh.
fn collision_geometry(link: &str) -> Result<Vec<LinkGeometry>> {
    let cuboid = |x: f64, y: f64, z: f64| Shape::Box {
        half_extents: [x / 2.0, y / 2.0, z / 2.0],
    };
    let finger = FINGERS
        .iter()
        .any(|f| link.starts_with(f))
        .then(|| &link[2..]);
    let (shape, centre) = match (link, finger) {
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
        ("thbase", _) | ("thhub", _) => return Ok(vec![connector()]),
        ("thproximal", _) => (cuboid(0.008, 0.008, 0.020), [0.0, 0.0, 0.019]),
        ("thmiddle", _) => (cuboid(0.008, 0.008, 0.015), [0.0, 0.0, 0.016]),
        _ => return surface_geometry(link),
    };
    Ok(vec![LinkGeometry {
        origin: Pose {
            rotation: crate::pose::IDENTITY,
            translation: centre,
        },
        shape,
    }])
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

    /// The built-in ShadowHand with the given options (`mesh_axes` is irrelevant: its meshes are
    /// already in the link conventions).
    pub fn shadowhand_with(options: &HandOptions) -> Result<HandModel> {
        let urdf = shadowhand_urdf();
        let tree = KinematicTree::from_urdf(&urdf)?;
        let links = tree.links();
        let visual = links
            .iter()
            .map(|l| surface_geometry(&l.name))
            .collect::<Result<Vec<_>>>()?;
        let collision = links
            .iter()
            .map(|l| collision_geometry(&l.name))
            .collect::<Result<Vec<_>>>()?;
        HandModel::assemble(urdf.name, tree, visual, collision, options)
    }
}
