//! A pinhole camera: look-at pose and perspective projection, and framing of a bounding box from a
//! viewing direction or from azimuth/elevation around it (world up = +z).
//!
//! View coordinates: `x` right, `y` up, `z` the distance along the viewing axis (positive in front).
//! A point at view coordinates `(x, y, z)` lands on pixel `(W/2 + f x / z, H/2 - f y / z)` with the focal
//! length `f = (H/2) / tan(fov_y / 2)` in pixels.

use geom::vec3::{add, cross, dot, norm, normalize, scale, sub, Vec3};
use geom::Aabb;

use crate::error::{Result, VizError};

/// Fraction of the frame the bounding sphere's silhouette fills when a box is framed (a small margin).
const FRAME_FILL: f64 = 0.95;

/// A perspective camera looking from `eye` at `target`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    fov_y: f64,
}

/// A point in view coordinates and its pixel position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projected {
    /// Pixel column (continuous; pixel `i` covers `[i, i + 1)`).
    pub x: f64,
    /// Pixel row, downwards.
    pub y: f64,
    /// Distance along the viewing axis.
    pub depth: f64,
}

impl Camera {
    /// A camera at `eye` looking at `target`, with `up` fixing the roll and vertical field of view
    /// `fov_y_deg` in `(0, 180)` degrees. Refuses coincident eye and target, `up` parallel to the view,
    /// and non-finite input.
    pub fn look_at(eye: Vec3, target: Vec3, up: Vec3, fov_y_deg: f64) -> Result<Self> {
        if eye.iter().chain(&target).chain(&up).any(|v| !v.is_finite()) {
            return Err(VizError::invalid(
                "camera eye, target and up must be finite",
            ));
        }
        if !(fov_y_deg > 0.0 && fov_y_deg < 180.0) {
            return Err(VizError::invalid(format!(
                "field of view {fov_y_deg} degrees, expected (0, 180)"
            )));
        }
        let view = sub(target, eye);
        if norm(view) <= 1e-12 {
            return Err(VizError::invalid("camera eye and target coincide"));
        }
        let forward = normalize(view);
        let side = cross(forward, up);
        if norm(side) <= 1e-9 * norm(up).max(1e-300) {
            return Err(VizError::invalid(
                "camera up vector is parallel to the viewing direction",
            ));
        }
        let right = normalize(side);
        Ok(Camera {
            eye,
            right,
            up: cross(right, forward),
            forward,
            fov_y: fov_y_deg.to_radians(),
        })
    }

    /// A camera that sees all of `bounds` from direction `toward_eye` (target → eye): it looks at the box
    /// centre from the distance at which the box's bounding sphere fills 95% of the narrower field of
    /// view of an image with `aspect = width / height`.
    pub fn framing(bounds: &Aabb, toward_eye: Vec3, fov_y_deg: f64, aspect: f64) -> Result<Self> {
        let extent = bounds.extent();
        if extent.iter().any(|e| !e.is_finite() || *e < 0.0) {
            return Err(VizError::invalid("cannot frame an empty or non-finite box"));
        }
        if !(aspect.is_finite() && aspect > 0.0) {
            return Err(VizError::invalid(format!("aspect ratio {aspect}")));
        }
        let dir = normalize(toward_eye);
        if norm(dir) == 0.0 || dir.iter().any(|v| !v.is_finite()) {
            return Err(VizError::invalid(
                "viewing direction must be a non-zero vector",
            ));
        }
        let radius = (norm(extent) / 2.0).max(1e-6);
        let half_y = fov_y_deg.to_radians() / 2.0;
        let half = half_y.min((aspect * half_y.tan()).atan());
        let distance = radius / (FRAME_FILL * half.sin()).min(0.999_999);
        let centre = bounds.center();
        let up = if dir[2].abs() > 0.999 {
            [0.0, 1.0, 0.0]
        } else {
            [0.0, 0.0, 1.0]
        };
        Camera::look_at(add(centre, scale(dir, distance)), centre, up, fov_y_deg)
    }

    /// [`Camera::framing`] from `azimuth_deg` (about +z, from +x) and `elevation_deg` (above the xy plane).
    pub fn orbit(
        bounds: &Aabb,
        azimuth_deg: f64,
        elevation_deg: f64,
        fov_y_deg: f64,
        aspect: f64,
    ) -> Result<Self> {
        Camera::framing(
            bounds,
            orbit_direction(azimuth_deg, elevation_deg),
            fov_y_deg,
            aspect,
        )
    }

    /// The camera position.
    pub fn eye(&self) -> Vec3 {
        self.eye
    }

    /// Unit vectors of the view frame: right, up, forward (world coordinates).
    pub fn basis(&self) -> [Vec3; 3] {
        [self.right, self.up, self.forward]
    }

    /// Vertical field of view in radians.
    pub fn fov_y(&self) -> f64 {
        self.fov_y
    }

    /// `p` in view coordinates `(x right, y up, z forward)`.
    pub fn to_view(&self, p: Vec3) -> Vec3 {
        let d = sub(p, self.eye);
        [dot(d, self.right), dot(d, self.up), dot(d, self.forward)]
    }

    /// Pixel position and depth of `p` in a `width × height` image; `None` behind or on the camera plane.
    pub fn project(&self, p: Vec3, width: u32, height: u32) -> Option<Projected> {
        let [x, y, z] = self.to_view(p);
        if z <= 0.0 {
            return None;
        }
        let f = self.focal_length(height);
        Some(Projected {
            x: width as f64 / 2.0 + f * x / z,
            y: height as f64 / 2.0 - f * y / z,
            depth: z,
        })
    }

    /// Focal length in pixels for an image `height` pixels tall: `(H/2) / tan(fov_y / 2)`.
    pub fn focal_length(&self, height: u32) -> f64 {
        height as f64 / 2.0 / (self.fov_y / 2.0).tan()
    }
}

/// The unit vector at `azimuth_deg` about +z from +x and `elevation_deg` above the xy plane.
pub fn orbit_direction(azimuth_deg: f64, elevation_deg: f64) -> Vec3 {
    let (sa, ca) = azimuth_deg.to_radians().sin_cos();
    let (se, ce) = elevation_deg.to_radians().sin_cos();
    [ce * ca, ce * sa, se]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Aabb {
        Aabb {
            min: [-0.5, -0.2, 0.0],
            max: [0.5, 0.2, 0.3],
        }
    }

    #[test]
    fn the_target_projects_to_the_image_centre() {
        let cam = Camera::look_at([3.0, -2.0, 1.0], [0.1, 0.2, 0.3], [0.0, 0.0, 1.0], 40.0)
            .expect("camera");
        let p = cam.project([0.1, 0.2, 0.3], 640, 480).expect("in front");
        assert!((p.x - 320.0).abs() < 1e-9 && (p.y - 240.0).abs() < 1e-9);
        let [r, u, f] = cam.basis();
        assert!(dot(r, u).abs() < 1e-12 && dot(u, f).abs() < 1e-12 && dot(r, f).abs() < 1e-12);
        // right-handed: right × up = backward
        let b = cross(r, u);
        assert!((dot(b, f) + 1.0).abs() < 1e-12);
    }

    #[test]
    fn framing_keeps_every_corner_inside_the_image() {
        for (az, el) in [
            (0.0, 0.0),
            (35.0, 20.0),
            (-120.0, 60.0),
            (200.0, -80.0),
            (10.0, 90.0),
        ] {
            for (w, h) in [(800u32, 600u32), (300, 900)] {
                let b = unit_box();
                let cam = Camera::orbit(&b, az, el, 35.0, w as f64 / h as f64).expect("camera");
                for i in 0..8 {
                    let c = [0, 1, 2].map(|k| if i >> k & 1 == 0 { b.min[k] } else { b.max[k] });
                    let p = cam.project(c, w, h).expect("in front");
                    assert!(
                        p.x > 0.0 && p.x < w as f64 && p.y > 0.0 && p.y < h as f64,
                        "az {az} el {el} {w}x{h}: corner at ({}, {})",
                        p.x,
                        p.y
                    );
                }
            }
        }
    }

    #[test]
    fn points_behind_the_camera_do_not_project() {
        let cam = Camera::look_at([0.0, -1.0, 0.0], [0.0; 3], [0.0, 0.0, 1.0], 50.0).expect("c");
        assert!(cam.project([0.0, -2.0, 0.0], 100, 100).is_none());
    }

    #[test]
    fn degenerate_cameras_are_refused() {
        let z = [0.0, 0.0, 1.0];
        assert!(Camera::look_at([0.0; 3], [0.0; 3], z, 40.0).is_err());
        assert!(Camera::look_at([0.0, 0.0, 2.0], [0.0; 3], z, 40.0).is_err());
        assert!(Camera::look_at([1.0, 0.0, 0.0], [0.0; 3], z, 0.0).is_err());
        assert!(Camera::look_at([f64::NAN, 0.0, 0.0], [0.0; 3], z, 40.0).is_err());
        assert!(Camera::framing(&Aabb::empty(), [1.0, 0.0, 0.0], 40.0, 1.0).is_err());
    }
}
