//! Pictures of grasps without a GPU or system libraries: a software z-buffer renderer of coloured
//! triangle meshes to PNG ([`render`], [`Image`]), contact sheets with a built-in bitmap font
//! ([`contact_sheet`]), the hand posed by a grasp ([`HandMeshes`]), and a self-contained offline HTML
//! viewer with inline WebGL and a canvas-2D fallback ([`write_viewer`]).
//!
//! The two calls most users need:
//! - [`write_viewer`]`(path, title, object, hand, grasps)` writes the HTML page;
//! - [`render_grasp_png`]`(path, object, hand, grasp, width, height)` writes a PNG of one grasp.

mod camera;
mod colour;
mod error;
mod font;
mod grasp_image;
mod image;
mod posed_hand;
mod raster;
mod scene;
mod sheet;
mod viewer;

pub use camera::{orbit_direction, Camera, Projected};
pub use colour::{lambert, shade, Rgb, BACKGROUND, HAND_COLOUR, OBJECT_COLOUR, TEXT_COLOUR};
pub use error::{Result, VizError};
pub use font::{draw_text, text_width, GLYPH_HEIGHT, GLYPH_WIDTH};
pub use grasp_image::{
    auto_view_direction, frame_grasp, framed_points, render_grasp, render_grasp_png,
    render_grasp_with, GraspShot, View, FOV_Y_DEG, FRAME_REACH_M,
};
pub use image::{Image, MAX_SIDE};
pub use posed_hand::{HandMeshes, LinkMesh};
pub use raster::{light_direction, render, RenderOptions};
pub use scene::{Scene, SceneMesh};
pub use sheet::{contact_sheet, SheetOptions, Tile};
pub use viewer::{
    read_viewer_data, viewer_html, viewer_page, write_viewer, GraspInfo, QuantisedMesh,
    ViewerCamera, ViewerData, ViewerGrasp, ViewerGraspEntry, ViewerLink, LINK_TRIANGLE_BUDGET,
    OBJECT_TRIANGLE_BUDGET, VIEWER_ASPECT, VIEWER_FORMAT,
};
