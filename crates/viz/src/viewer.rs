//! The offline HTML viewer: one self-contained page (no network, all code inline) that draws the object
//! and the hand posed by each grasp in 3D with mouse orbit and zoom, a selector over the grasps and, per
//! grasp, what an evaluation said about it. The page renders with WebGL and falls back to a canvas-2D
//! painter's-algorithm renderer where WebGL is unavailable (`page.html#canvas2d` asks for the fallback).
//!
//! Geometry is embedded once as JSON in a `<script type="application/json" id="gagrasp-data">` element
//! (see [`VIEWER_FORMAT`]): the object simplified to at most [`OBJECT_TRIANGLE_BUDGET`] triangles and
//! each hand link to at most [`LINK_TRIANGLE_BUDGET`], vertices quantised to 16 bits on their bounding
//! box; each grasp adds only its link poses (rotation and translation rounded to 1e-5) and its initial
//! view, so a page grows by about 2.8 kB per grasp of the 25-link ShadowHand (about 0.78 MB for a
//! 20,000-triangle object and the hand, 0.96 MB with 64 grasps).

use std::path::Path;

use geom::vec3::Vec3;
use geom::{Aabb, Mesh};
use hand::HandModel;
use serde::{Deserialize, Serialize};

use crate::camera::Camera;
use crate::colour::{Rgb, HAND_COLOUR, OBJECT_COLOUR};
use crate::error::Result;
use crate::grasp_image::{frame_grasp, View, FOV_Y_DEG};
use crate::posed_hand::HandMeshes;
use crate::raster::RenderOptions;
use geom::cluster_vertices;

/// Triangles kept of the object mesh in a page.
pub const OBJECT_TRIANGLE_BUDGET: usize = 20_000;
/// Triangles kept of each hand link in a page.
pub const LINK_TRIANGLE_BUDGET: usize = 1_200;
/// The `format` field of the embedded JSON.
pub const VIEWER_FORMAT: &str = "gagrasp-viewer/1";
/// Aspect ratio (width / height) the page's initial views are framed for; narrower windows step back.
pub const VIEWER_ASPECT: f64 = 1.6;
/// Direction of the initial view of a page without grasps: azimuth and elevation, degrees.
const OBJECT_VIEW_DEG: [f64; 2] = [30.0, 20.0];
/// Largest quantised coordinate (16 bits).
const QUANT_MAX: f64 = 65_535.0;
/// Decimal places kept of pose entries.
const POSE_DECIMALS: i32 = 5;

const TEMPLATE: &str = include_str!("viewer.html");
const SCRIPT: &str = include_str!("viewer.js");

/// What an evaluation says about one grasp (every field optional).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GraspInfo {
    /// Whether the grasp passed the success test.
    pub success: Option<bool>,
    /// Deepest penetration of the hand into the object, mm.
    pub penetration_mm: Option<f64>,
    /// Links in contact with the object.
    pub contacts: Option<usize>,
    /// Why the grasp could not be evaluated.
    pub error: Option<String>,
}

/// One grasp shown by the viewer.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewerGrasp {
    /// The grasp's position in its file (shown to the user).
    pub index: usize,
    /// The grasp vector `[t 3, r6 6, q n]`.
    pub values: Vec<f64>,
    /// Evaluation results, when known.
    pub info: Option<GraspInfo>,
}

impl ViewerGrasp {
    /// Grasps numbered by position, without evaluation results.
    pub fn numbered(grasps: &hand::GraspSet) -> Vec<ViewerGrasp> {
        grasps
            .iter()
            .enumerate()
            .map(|(index, g)| ViewerGrasp {
                index,
                values: g.to_vec(),
                info: None,
            })
            .collect()
    }
}

/// A mesh with vertices quantised on its bounding box: `p = origin + step · q`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuantisedMesh {
    pub name: String,
    pub colour: Rgb,
    pub origin: Vec3,
    pub step: f64,
    /// `[x0, y0, z0, x1, ...]` in `0..=65535`.
    pub positions: Vec<u16>,
    /// `[a0, b0, c0, a1, ...]` vertex indices.
    pub triangles: Vec<u32>,
}

impl QuantisedMesh {
    /// Quantises `positions` on their bounding box (error at most `step / 2` per coordinate).
    pub fn new(name: &str, colour: Rgb, positions: &[Vec3], triangles: &[[u32; 3]]) -> Self {
        let mut b = Aabb::empty();
        positions.iter().for_each(|p| b.grow(*p));
        let longest = b.extent().iter().copied().fold(0.0, f64::max);
        let step = if longest > 0.0 {
            longest / QUANT_MAX
        } else {
            1e-9
        };
        QuantisedMesh {
            name: name.to_string(),
            colour,
            origin: b.min,
            step,
            positions: positions
                .iter()
                .flat_map(|p| {
                    [0, 1, 2]
                        .map(|k| ((p[k] - b.min[k]) / step).round().clamp(0.0, QUANT_MAX) as u16)
                })
                .collect(),
            triangles: triangles.iter().flatten().copied().collect(),
        }
    }

    /// The decoded vertex positions.
    pub fn decoded(&self) -> Vec<Vec3> {
        self.positions
            .chunks_exact(3)
            .map(|q| [0, 1, 2].map(|k| self.origin[k] + self.step * q[k] as f64))
            .collect()
    }
}

/// One hand link of the page: its tree index and its mesh in the link frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewerLink {
    pub link: usize,
    #[serde(flatten)]
    pub mesh: QuantisedMesh,
}

/// An initial view of the page: the camera orbits `target` at `distance` (for [`VIEWER_ASPECT`]) from
/// azimuth and elevation `view` (degrees, world up +z).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewerCamera {
    pub target: Vec3,
    pub distance: f64,
    pub view: [f64; 2],
}

impl ViewerCamera {
    /// The orbit description of `camera`.
    fn of(camera: &Camera) -> Self {
        let [_, _, forward] = camera.basis();
        let eye = camera.eye();
        let target = camera.target();
        ViewerCamera {
            target,
            distance: geom::vec3::norm(geom::vec3::sub(eye, target)),
            view: [
                (-forward[1]).atan2(-forward[0]).to_degrees(),
                (-forward[2]).clamp(-1.0, 1.0).asin().to_degrees(),
            ],
        }
    }
}

/// One grasp of the page.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewerGraspEntry {
    /// Position in the grasp file.
    pub index: usize,
    /// Per page link (in the order of `hand`), 12 numbers: the rotation row by row, then the translation.
    pub poses: Vec<[f64; 12]>,
    /// The automatic view of this grasp (the one [`crate::render_grasp`] draws with [`View::Auto`]).
    pub camera: ViewerCamera,
    pub info: Option<GraspInfo>,
}

/// Everything the page embeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewerData {
    pub format: String,
    pub title: String,
    pub hand_name: String,
    pub fov_y_deg: f64,
    pub ambient: f64,
    /// The aspect ratio the views are framed for.
    pub viewer_aspect: f64,
    /// The initial view when there are no grasps.
    pub object_camera: ViewerCamera,
    pub object: QuantisedMesh,
    pub hand: Vec<ViewerLink>,
    pub grasps: Vec<ViewerGraspEntry>,
}

impl ViewerData {
    /// Builds the page's data; every grasp must be valid for `hand` (errors name the grasp's index).
    pub fn new(
        title: &str,
        object: &Mesh,
        hand: &HandModel,
        grasps: &[ViewerGrasp],
    ) -> Result<ViewerData> {
        let meshes = HandMeshes::new(hand, Some(LINK_TRIANGLE_BUDGET))?;
        let simplified = cluster_vertices(
            object.vertices(),
            object.triangles(),
            OBJECT_TRIANGLE_BUDGET,
        );
        let round = |v: f64| {
            let s = 10f64.powi(POSE_DECIMALS);
            (v * s).round() / s
        };
        let mut entries = Vec::with_capacity(grasps.len());
        for g in grasps {
            let poses = meshes.link_poses(hand, &g.values, g.index)?;
            let shot = frame_grasp(
                object,
                hand,
                &meshes,
                &g.values,
                g.index,
                View::Auto,
                VIEWER_ASPECT,
            )?;
            entries.push(ViewerGraspEntry {
                index: g.index,
                poses: meshes
                    .links()
                    .iter()
                    .map(|l| {
                        let p = &poses[l.link];
                        let r = p.rotation;
                        let t = p.translation;
                        [
                            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1],
                            r[2][2], t[0], t[1], t[2],
                        ]
                        .map(round)
                    })
                    .collect(),
                camera: ViewerCamera::of(&shot.camera),
                info: g.info.clone(),
            });
        }
        Ok(ViewerData {
            format: VIEWER_FORMAT.to_string(),
            title: title.to_string(),
            hand_name: hand.name().to_string(),
            fov_y_deg: FOV_Y_DEG,
            ambient: RenderOptions::default().ambient,
            viewer_aspect: VIEWER_ASPECT,
            object_camera: ViewerCamera::of(&Camera::framing_points(
                object.vertices(),
                crate::camera::orbit_direction(OBJECT_VIEW_DEG[0], OBJECT_VIEW_DEG[1]),
                FOV_Y_DEG,
                VIEWER_ASPECT,
            )?),
            object: QuantisedMesh::new(
                object.name(),
                OBJECT_COLOUR,
                &simplified.positions,
                &simplified.triangles,
            ),
            hand: meshes
                .links()
                .iter()
                .map(|l| ViewerLink {
                    link: l.link,
                    mesh: QuantisedMesh::new(&l.name, HAND_COLOUR, &l.positions, &l.triangles),
                })
                .collect(),
            grasps: entries,
        })
    }

    /// The page's JSON, safe inside a `<script>` element (every `<` written as `\u003c`).
    pub fn to_script_json(&self) -> Result<String> {
        let json = serde_json::to_string(self).map_err(|e| {
            crate::error::VizError::invalid(format!("viewer data cannot be serialised: {e}"))
        })?;
        Ok(json.replace('<', "\\u003c"))
    }
}

/// The complete HTML page for `data`.
pub fn viewer_page(data: &ViewerData) -> Result<String> {
    let json = data.to_script_json()?;
    Ok(fill_template(
        TEMPLATE,
        &[
            ("TITLE", &escape_html(&data.title)),
            ("DATA", &json),
            ("SCRIPT", SCRIPT),
        ],
    ))
}

/// The viewer page of `grasps` on `object` for `hand`.
pub fn viewer_html(
    title: &str,
    object: &Mesh,
    hand: &HandModel,
    grasps: &[ViewerGrasp],
) -> Result<String> {
    viewer_page(&ViewerData::new(title, object, hand, grasps)?)
}

/// Writes the viewer page atomically to `path` ([`geom::write_atomic`]).
pub fn write_viewer(
    path: &Path,
    title: &str,
    object: &Mesh,
    hand: &HandModel,
    grasps: &[ViewerGrasp],
) -> Result<()> {
    let page = viewer_html(title, object, hand, grasps)?;
    Ok(geom::write_atomic(path, page.as_bytes())?)
}

/// Extracts and parses the embedded JSON of a page written by [`viewer_page`].
pub fn read_viewer_data(page: &str) -> Result<ViewerData> {
    const OPEN: &str = r#"<script type="application/json" id="gagrasp-data">"#;
    let bad = |m: &str| crate::error::VizError::invalid(format!("not a viewer page: {m}"));
    let start = page.find(OPEN).ok_or_else(|| bad("no data element"))? + OPEN.len();
    let len = page[start..]
        .find("</script>")
        .ok_or_else(|| bad("unterminated data element"))?;
    serde_json::from_str(&page[start..start + len]).map_err(|e| bad(&e.to_string()))
}

/// Replaces each `{{KEY}}` of `template` by its value, in one pass (values are not searched).
fn fill_template(template: &str, values: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + values.iter().map(|v| v.1.len()).sum::<usize>());
    let mut rest = template;
    while let Some(open) = rest.find("{{") {
        out.push_str(&rest[..open]);
        let after = &rest[open + 2..];
        match after.find("}}").and_then(|close| {
            values
                .iter()
                .find(|(k, _)| *k == &after[..close])
                .map(|(_, v)| (close, v))
        }) {
            Some((close, v)) => {
                out.push_str(v);
                rest = &after[close + 2..];
            }
            None => {
                out.push_str("{{");
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// `text` with `& < > " '` written as HTML entities.
fn escape_html(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn templates_fill_in_one_pass() {
        let t = "a {{X}} b {{Y}} c {{Z}} {{";
        assert_eq!(
            fill_template(t, &[("X", "{{Y}}"), ("Y", "y")]),
            "a {{Y}} b y c {{Z}} {{"
        );
    }

    #[test]
    fn html_is_escaped() {
        assert_eq!(
            escape_html(r#"<a href="x">&'</a>"#),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;&lt;/a&gt;"
        );
    }

    #[test]
    fn quantisation_error_is_at_most_half_a_step() {
        let pts = vec![[0.013, -0.2, 0.05], [0.1, 0.31, -0.07], [0.05, 0.0, 0.0]];
        let q = QuantisedMesh::new("t", [0; 3], &pts, &[[0, 1, 2]]);
        for (a, b) in pts.iter().zip(q.decoded()) {
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() <= q.step / 2.0 + 1e-15);
            }
        }
        assert!((q.step - 0.51 / 65_535.0).abs() < 1e-15);
    }
}
