//! Pictures of one grasp: the object and the hand posed by the grasp, rendered in software, seen from a
//! chosen or an automatic direction.

use std::path::Path;

use geom::vec3::{add, cross, norm, normalize, scale, sub, Vec3};
use geom::Mesh;
use hand::HandModel;

use crate::camera::{orbit_direction, Camera};
use crate::colour::{HAND_COLOUR, OBJECT_COLOUR};
use crate::error::Result;
use crate::image::Image;
use crate::posed_hand::HandMeshes;
use crate::raster::{render, RenderOptions};
use crate::scene::{Scene, SceneMesh};

/// Vertical field of view of grasp pictures, degrees.
pub const FOV_Y_DEG: f64 = 30.0;
/// How far from the object's box the hand is framed in grasp pictures, metres.
pub const FRAME_REACH_M: f64 = 0.1;
/// Elevation of the automatic view above the plane that holds the approach direction, degrees.
const AUTO_ELEVATION_DEG: f64 = 25.0;

/// Where the camera of a grasp picture looks from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum View {
    /// From the side of the grasp (see [`auto_view_direction`]).
    Auto,
    /// From `azimuth_deg` about +z (from +x) and `elevation_deg` above the xy plane.
    Orbit {
        azimuth_deg: f64,
        elevation_deg: f64,
    },
}

/// The direction (object centre → camera) that shows a grasp from the side: perpendicular to the
/// approach vector `a` from the object's box centre to the hand's root (the wrist end, where the arm
/// comes from), namely `normalize(a × z)` (or +x when `a` is vertical), raised by 25° towards +z. The
/// arm then runs across the image instead of between the camera and the object.
pub fn auto_view_direction(object: &Mesh, hand: &HandModel, grasp: &[f64]) -> Result<Vec3> {
    let root = hand.root_pose(grasp)?.translation;
    let approach = sub(root, object.bounds().center());
    let side = cross(approach, [0.0, 0.0, 1.0]);
    let side = if norm(side) < 1e-9 * norm(approach).max(1e-12) {
        [1.0, 0.0, 0.0]
    } else {
        normalize(side)
    };
    let (s, c) = AUTO_ELEVATION_DEG.to_radians().sin_cos();
    Ok(normalize(add(scale(side, c), [0.0, 0.0, s])))
}

/// A grasp ready to draw: the posed hand, the camera framing it with the object, and the direction the
/// camera looks from.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspShot {
    /// The hand posed by the grasp, in [`HAND_COLOUR`].
    pub hand: SceneMesh,
    /// Frames [`framed_points`] from `direction`.
    pub camera: Camera,
    /// Unit vector from the target to the camera.
    pub direction: Vec3,
}

/// Poses `grasp` (the `index`-th, named in errors) and frames it with `object` from `view` for images of
/// aspect ratio `aspect = width / height`.
pub fn frame_grasp(
    object: &Mesh,
    hand: &HandModel,
    meshes: &HandMeshes,
    grasp: &[f64],
    index: usize,
    view: View,
    aspect: f64,
) -> Result<GraspShot> {
    let posed = meshes.posed(hand, grasp, index, HAND_COLOUR)?;
    let direction = match view {
        View::Auto => auto_view_direction(object, hand, grasp)?,
        View::Orbit {
            azimuth_deg,
            elevation_deg,
        } => orbit_direction(azimuth_deg, elevation_deg),
    };
    let camera =
        Camera::framing_points(&framed_points(object, &posed), direction, FOV_Y_DEG, aspect)?;
    Ok(GraspShot {
        hand: posed,
        camera,
        direction: normalize(direction),
    })
}

/// Renders the object and the hand posed by `grasp` (full-resolution link geometry), framing both.
pub fn render_grasp(
    object: &Mesh,
    hand: &HandModel,
    grasp: &[f64],
    view: View,
    options: &RenderOptions,
) -> Result<Image> {
    let meshes = HandMeshes::new(hand, None)?;
    render_grasp_with(object, hand, &meshes, grasp, view, options)
}

/// [`render_grasp`] with link meshes built once by the caller (for many pictures of one hand).
pub fn render_grasp_with(
    object: &Mesh,
    hand: &HandModel,
    meshes: &HandMeshes,
    grasp: &[f64],
    view: View,
    options: &RenderOptions,
) -> Result<Image> {
    // refuse a malformed grasp as a hand error (this API poses one grasp, so no index applies)
    hand.root_pose(grasp)?;
    let shot = frame_grasp(object, hand, meshes, grasp, 0, view, options.aspect())?;
    let mut scene = Scene::new();
    scene.push(SceneMesh::from_mesh(object, OBJECT_COLOUR));
    scene.push(shot.hand);
    render(&scene, &shot.camera, options)
}

/// Renders `grasp` from the automatic view at `width × height` (2× supersampled) and writes a PNG file
/// atomically.
pub fn render_grasp_png(
    path: &Path,
    object: &Mesh,
    hand: &HandModel,
    grasp: &[f64],
    width: u32,
    height: u32,
) -> Result<()> {
    let options = RenderOptions {
        width,
        height,
        ..RenderOptions::default()
    };
    render_grasp(object, hand, grasp, View::Auto, &options)?.write_png(path)
}

/// The points a grasp picture frames: the object's vertices and the posed hand's vertices within
/// [`FRAME_REACH_M`] of the object's box (the fingers and the palm; a long forearm runs out of the frame).
pub fn framed_points(object: &Mesh, hand_mesh: &SceneMesh) -> Vec<Vec3> {
    let object_box = object.bounds();
    let mut points = object.vertices().to_vec();
    points.extend(
        hand_mesh
            .positions()
            .iter()
            .filter(|p| object_box.distance_squared(**p) <= FRAME_REACH_M * FRAME_REACH_M),
    );
    points
}
