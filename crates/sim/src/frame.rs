//! The frame every test is simulated in, so that a verdict does not depend on where the input
//! scene sits (docs/protocol.md, "Invariance and stability").
//!
//! The scene frame of an object mesh has its origin at the solid's centre of mass and its axes
//! along the principal axes of its second moment (largest spread first), turned to a right-handed
//! frame. Object and grasps are mapped into it in f64 before anything is converted to the engine's
//! f32 or decomposed, so a mesh and its grasps moved together by any rigid motion give the same
//! scene up to f64 rounding (about 1e-16 m), which the conversion to f32 almost always removes:
//! the decomposition, the contacts and every step are then the same. Only the loads still see the
//! world: the six push directions are the input frame's axes, carried into the scene frame, and
//! the displacements are reported per input-frame direction.
//!
//! The principal axes are what a frame built from the mesh alone can offer; where they are not
//! unique the choice falls back on the mesh's own vertex order, which a rigid motion keeps:
//! - two or three second moments equal to within [`EIGEN_GAP`] (a body of revolution, a cube, a
//!   sphere): inside that eigenspace the axes come from the first vertices, in file order, that lie
//!   off the centre (and off the axes already chosen) by at least [`VERTEX_OFFSET`] of the body's
//!   radius of gyration;
//! - each axis is directed so that the surface's third moment along it is positive; a body
//!   symmetric about that plane (third moment below [`SKEW_TOLERANCE`]) takes the sign of the
//!   first vertex that lies off the plane.
//!
//! The order of the directions matters to `isaac`, whose six loads follow each other without a
//! reset; it is made a function of the set of directions in the scene frame, which every rotation
//! of the cube group (the rotations that map the six world axes onto themselves) leaves unchanged:
//! the pairs `±u` are taken by decreasing `|u · w|` for the fixed direction
//! `w = (3, 2, 1) / sqrt(14)`, the member with `u · w > 0` first. When the scene frame is the input
//! frame this is the anchor's order, `+x, -x, +y, -y, +z, -z`.

use geom::vec3::{cross, dot, norm, normalize, scale, sub, Vec3};
use geom::{MassProperties, Mesh, MeshValidation};
use hand::pose::mat_mul;
use hand::{matrix_to_rot6d, rot6d_to_matrix, Pose, Rot6dDecoding};

use crate::error::{Result, SimError};
use crate::protocol::DIRECTIONS;

/// Relative difference of two second moments (to the largest) under which their principal axes
/// count as undetermined; the axes of a gap above it are accurate to about `1e-16 / gap` rad.
pub const EIGEN_GAP: f64 = 1e-6;
/// Share of the radius of gyration by which a vertex must lie off the centre, an axis or a plane
/// to decide an axis or a sign.
pub const VERTEX_OFFSET: f64 = 0.1;
/// Third moment (relative to `area * radius^3`) under which a body counts as symmetric about a
/// principal plane.
pub const SKEW_TOLERANCE: f64 = 1e-6;

/// The tie-breaking direction of the load order (see the module docs).
const ORDER_DIRECTION: Vec3 = [
    0.801_783_725_737_273_2,
    0.534_522_483_824_848_8,
    0.267_261_241_912_424_4,
];

/// The scene frame of an object and the load directions in it.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneFrame {
    /// Input coordinates to scene coordinates.
    to_scene: Pose,
    /// The loads in the order they run: (index into [`DIRECTIONS`], direction in the scene frame).
    loads: [(usize, Vec3); 6],
}

impl SceneFrame {
    /// The scene frame of `mesh` (see the module docs). `name` labels the error of a mesh that
    /// bounds no volume.
    pub fn of(name: &str, mesh: &Mesh) -> Result<SceneFrame> {
        let mass = MassProperties::of(mesh).ok_or_else(|| SimError::Decomposition {
            object: name.to_string(),
            reason: "the mesh bounds no volume (flat or degenerate)".into(),
        })?;
        let axes = principal_axes(mesh, &mass);
        let rotation = [axes[0], axes[1], axes[2]];
        let c = mass.centroid;
        let t = hand::pose::mat_vec(&rotation, c);
        let to_scene = Pose {
            rotation,
            translation: [-t[0], -t[1], -t[2]],
        };
        Ok(SceneFrame {
            loads: load_order(&to_scene),
            to_scene,
        })
    }

    /// The map from input coordinates to scene coordinates.
    pub fn to_scene(&self) -> &Pose {
        &self.to_scene
    }

    /// The solid's centre of mass in input coordinates: the scene frame's origin, carried back.
    pub fn centre_of_mass(&self) -> Vec3 {
        self.to_scene.inverse().translation
    }

    /// The loads in the order the test runs them: the index of each input-frame direction in
    /// [`DIRECTIONS`] and that direction in the scene frame.
    pub fn loads(&self) -> &[(usize, Vec3); 6] {
        &self.loads
    }

    /// The mesh in scene coordinates.
    pub fn mesh(&self, mesh: &Mesh) -> Result<Mesh> {
        let validation = MeshValidation {
            max_extent: f64::INFINITY,
            ..MeshValidation::default()
        };
        mesh.map_vertices(&validation, |v| self.to_scene.apply(v))
            .map_err(|source| SimError::Mesh {
                object: mesh.name().to_string(),
                source,
            })
    }

    /// A grasp `[t, r6, q]` in scene coordinates, its root on the evaluation grid
    /// ([`crate::grid::root`]): the root moves with the frame and its rotation (decoded with
    /// `decoding`) turns with it; the joints stay.
    pub fn grasp(&self, grasp: &[f64], decoding: Rot6dDecoding) -> SceneGrasp {
        let mut out = grasp.to_vec();
        if grasp.len() >= 9 {
            let r6: [f64; 6] = std::array::from_fn(|k| grasp[3 + k]);
            let rotation = mat_mul(&self.to_scene.rotation, &rot6d_to_matrix(&r6, decoding));
            out[..3].copy_from_slice(&self.to_scene.apply([grasp[0], grasp[1], grasp[2]]));
            out[3..9].copy_from_slice(&matrix_to_rot6d(&rotation));
        }
        if out.len() >= 9 {
            crate::grid::root(&mut out[..9]);
        }
        SceneGrasp(out)
    }
}

/// A grasp vector `[t, r6, q]` in an object's scene frame, made by [`SceneFrame::grasp`]: the
/// type keeps input-frame and scene-frame grasps apart.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneGrasp(Vec<f64>);

impl SceneGrasp {
    /// The vector.
    pub fn as_slice(&self) -> &[f64] {
        &self.0
    }

    /// The joint coordinates.
    pub fn joints(&self) -> &[f64] {
        &self.0[9.min(self.0.len())..]
    }
}

/// The rows of the rotation from input to scene coordinates: the principal axes, largest second
/// moment first, made unique as the module docs say.
fn principal_axes(mesh: &Mesh, mass: &MassProperties) -> [Vec3; 3] {
    let (values, vectors) = geom::symmetric_eigen(&mass.second_moment);
    let scale_of = values[0].abs().max(f64::MIN_POSITIVE);
    let radius = (values.iter().sum::<f64>().abs() / mass.volume).sqrt();
    let offsets: Vec<Vec3> = mesh
        .vertices()
        .iter()
        .map(|&v| sub(v, mass.centroid))
        .collect();
    let distinct = |i: usize, j: usize| (values[i] - values[j]).abs() > EIGEN_GAP * scale_of;
    let mut axes = vectors;
    match (distinct(0, 1), distinct(1, 2)) {
        (true, true) => {}
        (true, false) => {
            // axes 1 and 2 span a degenerate plane orthogonal to axis 0
            if let Some(a) = first_off(&offsets, &[axes[0]], radius) {
                axes[1] = a;
                axes[2] = cross(axes[0], a);
            }
        }
        (false, true) => {
            if let Some(a) = first_off(&offsets, &[axes[2]], radius) {
                axes[0] = a;
                axes[1] = cross(axes[2], a);
            }
        }
        (false, false) => {
            if let Some(a) = first_off(&offsets, &[], radius) {
                axes[0] = a;
                if let Some(b) = first_off(&offsets, &[a], radius) {
                    axes[1] = b;
                    axes[2] = cross(a, b);
                }
            }
        }
    }
    for axis in axes.iter_mut().take(2) {
        let sign = direction_sign(mesh, mass.centroid, &offsets, *axis, radius);
        *axis = scale(*axis, sign);
    }
    axes[2] = normalize(cross(axes[0], axes[1]));
    axes
}

/// The unit direction of the first offset whose component orthogonal to every unit vector in
/// `span` is at least [`VERTEX_OFFSET`] of `radius`; that component, normalised.
fn first_off(offsets: &[Vec3], span: &[Vec3], radius: f64) -> Option<Vec3> {
    offsets.iter().find_map(|&p| {
        let rest = span.iter().fold(p, |r, &u| sub(r, scale(u, dot(r, u))));
        (norm(rest) >= VERTEX_OFFSET * radius).then(|| normalize(rest))
    })
}

/// `+1` or `-1`: the sign of the surface's third moment along `axis`, or where that vanishes, of
/// the first vertex off the plane through the centroid normal to `axis`.
fn direction_sign(mesh: &Mesh, centroid: Vec3, offsets: &[Vec3], axis: Vec3, radius: f64) -> f64 {
    let mut skew = 0.0;
    let mut area = 0.0;
    for t in 0..mesh.triangles().len() {
        let [a, b, c] = mesh.triangle(t);
        let w = norm(cross(sub(b, a), sub(c, a))) / 2.0;
        let x = dot(
            sub(
                scale(geom::vec3::add(geom::vec3::add(a, b), c), 1.0 / 3.0),
                centroid,
            ),
            axis,
        );
        skew += w * x * x * x;
        area += w;
    }
    if skew.abs() > SKEW_TOLERANCE * area * radius.powi(3) {
        return skew.signum();
    }
    offsets
        .iter()
        .map(|&p| dot(p, axis))
        .find(|x| x.abs() >= VERTEX_OFFSET * radius)
        .map_or(1.0, f64::signum)
}

/// The order of the six loads (see the module docs).
fn load_order(to_scene: &Pose) -> [(usize, Vec3); 6] {
    let mut pairs: Vec<(f64, usize, usize)> = (0..3)
        .map(|axis| {
            let plus = 2 * axis;
            let u = to_scene.rotate(DIRECTIONS[plus]);
            let along = dot(u, ORDER_DIRECTION);
            if along >= 0.0 {
                (along, plus, plus + 1)
            } else {
                (-along, plus + 1, plus)
            }
        })
        .collect();
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    let order: Vec<usize> = pairs.iter().flat_map(|&(_, a, b)| [a, b]).collect();
    std::array::from_fn(|k| (order[k], to_scene.rotate(DIRECTIONS[order[k]])))
}
