//! Software rendering of a [`Scene`]: flat-shaded triangles rasterised with a depth buffer.
//!
//! Each triangle is projected by the [`Camera`], covered pixels are found with edge functions at pixel
//! centres, and depth is resolved per pixel by interpolating `1/z` linearly in screen space (exact for
//! perspective projection; nearest wins). The colour is the mesh colour times the Lambert factor
//! `ambient + (1 - ambient) |n · l|` of the face normal `n` and a light `l` fixed to the camera (above,
//! to the left and behind the viewer). Anti-aliasing: render `supersample²` samples per pixel on a
//! regular grid and average them ([`Image::downsample`]). Triangles with a vertex behind the near
//! distance are skipped (the framing cameras keep the whole scene in front).

use geom::vec3::{add, cross, normalize, scale, sub, Vec3};

use crate::camera::{Camera, Projected};
use crate::colour::{lambert, shade, Rgb, BACKGROUND};
use crate::error::{Result, VizError};
use crate::image::Image;
use crate::scene::Scene;

/// The nearest depth drawn, metres.
const NEAR: f64 = 1e-4;

/// How a scene becomes an image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Output width in pixels.
    pub width: u32,
    /// Output height in pixels.
    pub height: u32,
    /// Samples per pixel along each axis (1 = no anti-aliasing, 1 to 8).
    pub supersample: u32,
    /// Background colour.
    pub background: Rgb,
    /// Ambient share of the lighting, in `[0, 1]`.
    pub ambient: f64,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 1024,
            height: 768,
            supersample: 2,
            background: BACKGROUND,
            ambient: 0.35,
        }
    }
}

impl RenderOptions {
    /// `width / height`.
    pub fn aspect(&self) -> f64 {
        self.width as f64 / self.height.max(1) as f64
    }
}

/// The direction towards the light for `camera`: from behind the viewer, above and to the left.
pub fn light_direction(camera: &Camera) -> Vec3 {
    let [right, up, forward] = camera.basis();
    normalize(add(
        add(scale(forward, -1.0), scale(up, 0.55)),
        scale(right, -0.35),
    ))
}

/// Renders `scene` through `camera`.
pub fn render(scene: &Scene, camera: &Camera, options: &RenderOptions) -> Result<Image> {
    if !(1..=8).contains(&options.supersample) {
        return Err(VizError::invalid(format!(
            "supersample {}, expected 1 to 8",
            options.supersample
        )));
    }
    if !(0.0..=1.0).contains(&options.ambient) {
        return Err(VizError::invalid(format!(
            "ambient {}, expected [0, 1]",
            options.ambient
        )));
    }
    let s = options.supersample;
    let (w, h) = (
        options.width.saturating_mul(s),
        options.height.saturating_mul(s),
    );
    crate::image::check_size(options.width, options.height)?;
    let mut target = Target {
        image: Image::new(w, h, options.background)?,
        inv_depth: vec![0.0; w as usize * h as usize],
    };
    let light = light_direction(camera);
    for mesh in scene.meshes() {
        let projected: Vec<Option<Projected>> = mesh
            .positions()
            .iter()
            .map(|&p| camera.project(p, w, h).filter(|q| q.depth > NEAR))
            .collect();
        for t in mesh.triangles() {
            let [Some(a), Some(b), Some(c)] = t.map(|v| projected[v as usize]) else {
                continue;
            };
            let [pa, pb, pc] = t.map(|v| mesh.positions()[v as usize]);
            let n = normalize(cross(sub(pb, pa), sub(pc, pa)));
            let intensity = lambert(geom::vec3::dot(n, light), options.ambient);
            target.fill([a, b, c], shade(mesh.colour(), intensity));
        }
    }
    target.image.downsample(s)
}

/// The supersampled colour buffer and its `1/z` depth buffer (0 = empty).
struct Target {
    image: Image,
    inv_depth: Vec<f64>,
}

impl Target {
    /// Fills the pixels whose centres the triangle covers where it is nearer than what is there.
    fn fill(&mut self, v: [Projected; 3], colour: Rgb) {
        let edge = |a: &Projected, b: &Projected, x: f64, y: f64| {
            (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x)
        };
        let area = edge(&v[0], &v[1], v[2].x, v[2].y);
        if area.abs() < 1e-12 {
            return;
        }
        let (w, h) = (self.image.width() as f64, self.image.height() as f64);
        let min_x = v.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
        let max_x = v.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
        let min_y = v.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
        let max_y = v.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max);
        // pixel i is sampled at i + 0.5
        let x0 = (min_x - 0.5).ceil().max(0.0);
        let x1 = (max_x - 0.5).floor().min(w - 1.0);
        let y0 = (min_y - 0.5).ceil().max(0.0);
        let y1 = (max_y - 0.5).floor().min(h - 1.0);
        if x0 > x1 || y0 > y1 {
            return;
        }
        let inv = v.map(|p| 1.0 / p.depth);
        let width = self.image.width() as usize;
        for y in y0 as i64..=y1 as i64 {
            let py = y as f64 + 0.5;
            for x in x0 as i64..=x1 as i64 {
                let px = x as f64 + 0.5;
                let b0 = edge(&v[1], &v[2], px, py) / area;
                let b1 = edge(&v[2], &v[0], px, py) / area;
                let b2 = 1.0 - b0 - b1;
                if b0 < 0.0 || b1 < 0.0 || b2 < 0.0 {
                    continue;
                }
                let z = b0 * inv[0] + b1 * inv[1] + b2 * inv[2];
                let i = y as usize * width + x as usize;
                if z > self.inv_depth[i] {
                    self.inv_depth[i] = z;
                    self.image.set_pixel(x, y, colour);
                }
            }
        }
    }
}
