//! A pinhole camera: look-at pose and perspective projection, and framing of a bounding box from a
//! viewing direction or from azimuth/elevation around it (world up = +z).
//!
//! View coordinates: `x` right, `y` up, `z` the distance along the viewing axis (positive in front).
//! A point at view coordinates `(x, y, z)` lands on pixel `(W/2 + f x / z, H/2 - f y / z)` with the focal
//! length `f = (H/2) / tan(fov_y / 2)` in pixels.

use geom::vec3::{add, cross, dot, norm, normalize, scale, sub, Vec3};
use geom::Aabb;

use crate::error::{Result, VizError};

/// Fraction of each half-width of the field of view a framed box may fill (a small margin).
const FRAME_FILL: f64 = 0.85;

/// A perspective camera looking from `eye` at `target`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    eye: Vec3,
    target: Vec3,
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
            target,
            right,
            up: cross(right, forward),
            forward,
            fov_y: fov_y_deg.to_radians(),
        })
    }

    /// A camera that sees all of `bounds` from direction `toward_eye` (target → eye):
    /// [`Camera::framing_points`] of the box's eight corners.
    pub fn framing(bounds: &Aabb, toward_eye: Vec3, fov_y_deg: f64, aspect: f64) -> Result<Self> {
        let extent = bounds.extent();
        if extent.iter().any(|e| !e.is_finite() || *e < 0.0) {
            return Err(VizError::invalid("cannot frame an empty or non-finite box"));
        }
        let corners: Vec<Vec3> = (0..8)
            .map(|i| {
                [0, 1, 2].map(|k| {
                    if i >> k & 1 == 0 {
                        bounds.min[k]
                    } else {
                        bounds.max[k]
                    }
                })
            })
            .collect();
        Camera::framing_points(&corners, toward_eye, fov_y_deg, aspect)
    }

    /// A camera looking along `-toward_eye` that fits `points` tightly: every point lies within 85% of
    /// the half-widths of the field of view (vertical `fov_y_deg`, horizontal from
    /// `aspect = width / height`). For a target `c` and a point at offset `(o_x, o_y, o_z)` from it in
    /// the view frame, the point fits at distance `d ≥ |o_x| / (0.85 tan(fov_x / 2)) - o_z` (and the same
    /// with `y`); the target starts at the points' box centre and moves once, parallel to the image
    /// plane, to the middle of the points' angular extent, and the distance is then refitted.
    pub fn framing_points(
        points: &[Vec3],
        toward_eye: Vec3,
        fov_y_deg: f64,
        aspect: f64,
    ) -> Result<Self> {
        if points.is_empty() || points.iter().flatten().any(|v| !v.is_finite()) {
            return Err(VizError::invalid(
                "cannot frame an empty or non-finite point set",
            ));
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
        let mut bounds = Aabb::empty();
        points.iter().for_each(|p| bounds.grow(*p));
        let up = if dir[2].abs() > 0.999 {
            [0.0, 1.0, 0.0]
        } else {
            [0.0, 0.0, 1.0]
        };
        // orientation first (at unit distance from the box centre), then target and distance
        let centre = bounds.center();
        let probe = Camera::look_at(add(centre, dir), centre, up, fov_y_deg)?;
        let tan_y = FRAME_FILL * (probe.fov_y / 2.0).tan();
        let tan_x = aspect * tan_y;
        let min_distance = 1e-3_f64.max(norm(bounds.extent()) * 0.025);
        let fit = |target: Vec3| {
            let offsets: Vec<Vec3> = points
                .iter()
                .map(|&p| {
                    let o = sub(p, target);
                    [dot(o, probe.right), dot(o, probe.up), dot(o, probe.forward)]
                })
                .collect();
            let d = offsets.iter().fold(min_distance, |d, o| {
                d.max(o[0].abs() / tan_x - o[2])
                    .max(o[1].abs() / tan_y - o[2])
                    .max(min_distance - o[2])
            });
            // the middle of the angular extent, as a shift of the target at distance d
            let range = |k: usize| {
                let (lo, hi) =
                    offsets
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), o| {
                            let a = o[k] / (d + o[2]);
                            (lo.min(a), hi.max(a))
                        });
                (lo + hi) / 2.0 * d
            };
            (d, range(0), range(1))
        };
        let (_, sx, sy) = fit(centre);
        let target = add(centre, add(scale(probe.right, sx), scale(probe.up, sy)));
        let (distance, _, _) = fit(target);
        Camera::look_at(add(target, scale(dir, distance)), target, up, fov_y_deg)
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

    /// The point looked at.
    pub fn target(&self) -> Vec3 {
        self.target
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
    fn point_framing_is_tight_and_centred() {
        // an elongated diagonal cloud: its box is much larger on screen than the points
        let points: Vec<Vec3> = (0..50)
            .map(|i| {
                let t = i as f64 / 49.0;
                [0.3 * t, 0.2 * t, 0.1 * t - 0.02 * (t * 7.0).sin()]
            })
            .collect();
        for (az, el) in [(-60.0, 10.0), (120.0, 40.0)] {
            let (w, h) = (640u32, 480u32);
            let cam = Camera::framing_points(&points, orbit_direction(az, el), 30.0, 4.0 / 3.0)
                .expect("camera");
            let px: Vec<Projected> = points
                .iter()
                .map(|&p| cam.project(p, w, h).expect("in front"))
                .collect();
            let (x0, x1) = px
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.x), b.max(p.x)));
            let (y0, y1) = px
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.y), b.max(p.y)));
            assert!(x0 > 0.0 && x1 < w as f64 && y0 > 0.0 && y1 < h as f64);
            // the limiting axis spans 85% of the frame, about its centre
            let fill = ((x1 - x0) / w as f64).max((y1 - y0) / h as f64);
            assert!((fill - 0.85).abs() < 0.03, "az {az}: fill {fill}");
            assert!(
                ((x0 + x1) / 2.0 - 320.0).abs() < 0.03 * w as f64,
                "{x0} {x1}"
            );
            assert!(
                ((y0 + y1) / 2.0 - 240.0).abs() < 0.03 * h as f64,
                "{y0} {y1}"
            );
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
        assert!(Camera::framing_points(&[], [1.0, 0.0, 0.0], 40.0, 1.0).is_err());
        assert!(Camera::framing_points(&[[0.0; 3]], [0.0; 3], 40.0, 1.0).is_err());
    }
}
