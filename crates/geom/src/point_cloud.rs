//! Object point clouds: loading (PLY, NPY, XYZ text), validation, resampling to the model's size,
//! and single-view partial clouds made from a mesh.

use std::fs;
use std::path::Path;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{GeomError, Result};
use crate::mesh::{Aabb, Mesh};
use crate::sampling::sample_surface;
use crate::vec3::{cross, dot, norm, scale, sub, Vec3};

/// Fewest points a cloud may have before [`PointCloud::resample`] refuses it: below this, repeating
/// points to reach the model's 2048 would invent most of the shape.
pub const MIN_CLOUD_POINTS: usize = 256;

/// Surfaces seen at a grazing angle (|cos| below this) give no depth samples.
const GRAZING_COSINE: f64 = 0.05;

/// Largest extent (m) of a cloud accepted as an object, as for meshes.
const MAX_EXTENT: f64 = 10.0;

/// A validated object point cloud in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloud {
    name: String,
    points: Vec<Vec3>,
}

impl PointCloud {
    /// A cloud of `points`, refused when empty, when a coordinate is not finite, or when its extent
    /// exceeds 10 m (millimetres, most likely).
    pub fn new(name: impl Into<String>, points: Vec<Vec3>) -> Result<Self> {
        let name = name.into();
        if points.is_empty() {
            return Err(GeomError::Empty {
                name,
                vertices: 0,
                triangles: 0,
            });
        }
        if let Some((index, &value)) = points
            .iter()
            .enumerate()
            .find(|(_, p)| p.iter().any(|c| !c.is_finite()))
        {
            return Err(GeomError::NonFinite { name, index, value });
        }
        let cloud = PointCloud { name, points };
        let extent = cloud.bounds().extent();
        let largest = extent[0].max(extent[1]).max(extent[2]);
        if largest > MAX_EXTENT {
            return Err(GeomError::AbsurdExtent {
                name: cloud.name,
                extent: largest,
                limit: MAX_EXTENT,
            });
        }
        Ok(cloud)
    }

    /// The source's name (a path for loaded clouds).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The points.
    pub fn points(&self) -> &[Vec3] {
        &self.points
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Never true: an empty cloud is refused on construction.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The axis-aligned bounds.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::empty();
        for &p in &self.points {
            b.grow(p);
        }
        b
    }

    /// The cloud scaled by `factor` about the origin (e.g. 0.001 for a cloud in millimetres).
    pub fn scaled(&self, factor: f64) -> Result<Self> {
        PointCloud::new(
            self.name.clone(),
            self.points.iter().map(|&p| scale(p, factor)).collect(),
        )
    }

    /// Exactly `n` points, deterministic for `seed`: a random subset without replacement when the
    /// cloud has at least `n`; otherwise every point once plus `n - len` drawn with replacement.
    /// Clouds with fewer than [`MIN_CLOUD_POINTS`] points are refused.
    pub fn resample(&self, n: usize, seed: u64) -> Result<Vec<Vec3>> {
        if self.points.len() < MIN_CLOUD_POINTS.min(n) {
            return Err(GeomError::InvalidArgument(format!(
                "{}: {} points is too few to stand for the object (at least {} needed; the model \
                 sees {n})",
                self.name,
                self.points.len(),
                MIN_CLOUD_POINTS.min(n)
            )));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = self.points.clone();
        if out.len() >= n {
            out.shuffle(&mut rng);
            out.truncate(n);
        } else {
            let m = self.points.len();
            for _ in m..n {
                out.push(self.points[rng.random_range(0..m)]);
            }
        }
        Ok(out)
    }
}

/// Loads a point cloud, choosing the format by extension: `.ply` (the `vertex` element's x, y, z;
/// faces, if any, are ignored), `.npy` (an `[N, 3]` or `[N, k >= 3]` array of f32 or f64, the
/// first three columns used), `.xyz` / `.txt` / `.pts` (one point per line, the first three
/// numbers separated by spaces, tabs or commas; blank lines and `#` comments skipped).
pub fn load_point_cloud(path: impl AsRef<Path>) -> Result<PointCloud> {
    let path = path.as_ref();
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let points = match extension.as_str() {
        "ply" => read_ply_points(path)?,
        "npy" => read_npy_points(path)?,
        "xyz" | "txt" | "pts" => read_text_points(path)?,
        _ => {
            return Err(GeomError::malformed(
                path,
                "point cloud",
                format!(
                    "unsupported extension {extension:?} (expected .ply, .npy, .xyz, .txt or .pts)"
                ),
            ))
        }
    };
    PointCloud::new(path.display().to_string(), points)
}

fn read_text_points(path: &Path) -> Result<Vec<Vec3>> {
    let text = fs::read_to_string(path).map_err(|e| GeomError::io(path, "cannot read", e))?;
    let mut points = Vec::new();
    for (line_no, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let values: Vec<&str> = line
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|s| !s.is_empty())
            .collect();
        if values.len() < 3 {
            return Err(GeomError::malformed(
                path,
                "XYZ text",
                format!(
                    "line {}: expected 3 numbers, found {}",
                    line_no + 1,
                    values.len()
                ),
            ));
        }
        let mut p = [0.0; 3];
        for (k, v) in values.iter().take(3).enumerate() {
            p[k] = v.parse().map_err(|_| {
                GeomError::malformed(
                    path,
                    "XYZ text",
                    format!("line {}: {v:?} is not a number", line_no + 1),
                )
            })?;
        }
        points.push(p);
    }
    Ok(points)
}

fn read_npy_points(path: &Path) -> Result<Vec<Vec3>> {
    let bad = |m: String| GeomError::malformed(path, "NPY", m);
    match crate::npy::read_npy(path)? {
        crate::npy::NpyArray::Numeric { shape, data } if shape.len() == 2 && shape[1] >= 3 => {
            Ok(data
                .chunks_exact(shape[1])
                .map(|r| [r[0], r[1], r[2]])
                .collect())
        }
        crate::npy::NpyArray::Numeric { shape, .. } => Err(bad(format!(
            "shape {shape:?}: expected [N, 3] (or [N, k >= 3])"
        ))),
        crate::npy::NpyArray::Strings { .. } => Err(bad("holds strings, not coordinates".into())),
    }
}

fn read_ply_points(path: &Path) -> Result<Vec<Vec3>> {
    use ply_rs_bw::ply::Property;
    let bytes = fs::read(path).map_err(|e| GeomError::io(path, "cannot read", e))?;
    let parser = ply_rs_bw::parser::Parser::<ply_rs_bw::ply::DefaultElement>::new();
    let ply = parser
        .read_ply(&mut std::io::Cursor::new(bytes))
        .map_err(|e| GeomError::malformed(path, "PLY", e.to_string()))?;
    let scalar = |p: &Property| -> Option<f64> {
        Some(match *p {
            Property::Float(v) => v as f64,
            Property::Double(v) => v,
            Property::Int(v) => v as f64,
            Property::Short(v) => v as f64,
            Property::Char(v) => v as f64,
            _ => return None,
        })
    };
    let vertices = ply
        .payload
        .get("vertex")
        .ok_or_else(|| GeomError::malformed(path, "PLY", "no \"vertex\" element"))?;
    vertices
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let mut p = [0.0; 3];
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                p[k] = v.get(*axis).and_then(scalar).ok_or_else(|| {
                    GeomError::malformed(
                        path,
                        "PLY",
                        format!("vertex {i} has no numeric property {axis:?}"),
                    )
                })?;
            }
            Ok(p)
        })
        .collect()
}

/// A single-view partial cloud of `mesh`, as a depth camera looking along `view` would see it.
///
/// A z-buffer of square pixels of side `pixel` (m) on the image plane perpendicular to `view`
/// (orthographic projection) is filled with the nearest depth of dense surface samples (about 16
/// per pixel of surface area, so that no pixel of the front surface is left empty and shows the
/// back); then `4 n` fresh samples are kept when they face the camera (normal · view below
/// -0.05: back faces and grazing ones are not seen) and their depth is within `pixel` of their
/// pixel's nearest. Returns at most `n` visible points (fewer if less is visible), deterministic for `seed`.
pub fn single_view_cloud(
    mesh: &Mesh,
    view: Vec3,
    n: usize,
    pixel: f64,
    seed: u64,
) -> Result<Vec<Vec3>> {
    let length = norm(view);
    let usable = |x: f64| x > 0.0 && x.is_finite();
    if !usable(length) || !usable(pixel) {
        return Err(GeomError::InvalidArgument(format!(
            "single-view cloud: view direction {view:?} and pixel {pixel} must be non-zero and finite"
        )));
    }
    let d = scale(view, 1.0 / length);
    let helper = if d[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let u = {
        let c = cross(d, helper);
        scale(c, 1.0 / norm(c))
    };
    let v = cross(d, u);
    let dense = ((16.0 * mesh.area() / (pixel * pixel)).ceil() as usize).clamp(4 * n, 4_000_000);
    let depth_samples = sample_surface(mesh, dense, seed);
    let samples = sample_surface(mesh, 4 * n, seed ^ 0x5851_f42d_4c95_7f2d);
    let origin = mesh.bounds().min;
    let key = |p: Vec3| {
        let q = sub(p, origin);
        (
            (dot(q, u) / pixel).floor() as i64,
            (dot(q, v) / pixel).floor() as i64,
        )
    };
    let mut nearest: std::collections::HashMap<(i64, i64), f64> = std::collections::HashMap::new();
    for &p in &depth_samples.points {
        let depth = dot(p, d);
        nearest
            .entry(key(p))
            .and_modify(|z| *z = z.min(depth))
            .or_insert(depth);
    }
    let mut visible: Vec<Vec3> = samples
        .points
        .iter()
        .zip(&samples.normals)
        .filter(|(&p, &normal)| {
            dot(normal, d) < -GRAZING_COSINE
                && nearest
                    .get(&key(p))
                    .is_some_and(|&z| dot(p, d) <= z + pixel)
        })
        .map(|(&p, _)| p)
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    visible.shuffle(&mut rng);
    visible.truncate(n);
    Ok(visible)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::{box_mesh, sphere_mesh};

    fn temp(name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("geom-cloud-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        fs::write(&p, bytes).unwrap();
        p
    }

    #[test]
    fn text_npy_and_ply_loaders_agree() {
        let pts = [[0.0, 0.1, 0.2], [-0.05, 0.03, 0.01], [0.02, -0.04, 0.07]];
        let text = "# x y z\n0 0.1 0.2\n-0.05,0.03,0.01\n\n0.02\t-0.04 0.07 1.0\n";
        let a = load_point_cloud(temp("a.xyz", text.as_bytes())).unwrap();
        let flat: Vec<f64> = pts.iter().flatten().copied().collect();
        let npy = crate::npy::npy_f64(&[3, 3], &flat);
        let b = load_point_cloud(temp("b.npy", &npy)).unwrap();
        let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                   property float z\nend_header\n0 0.1 0.2\n-0.05 0.03 0.01\n0.02 -0.04 0.07\n";
        let c = load_point_cloud(temp("c.ply", ply.as_bytes())).unwrap();
        for cloud in [&a, &b, &c] {
            assert_eq!(cloud.len(), 3);
            for (p, q) in cloud.points().iter().zip(&pts) {
                for k in 0..3 {
                    assert!((p[k] - q[k]).abs() < 1e-7, "{p:?} vs {q:?}");
                }
            }
        }
    }

    #[test]
    fn bad_clouds_are_refused_with_their_name() {
        let e = load_point_cloud(temp("nan.xyz", b"0 0 0\nnan 0 0\n")).unwrap_err();
        assert!(e.to_string().contains("vertex 1 is not finite"), "{e}");
        let e = load_point_cloud(temp("short.xyz", b"0 0 0\n1 2\n")).unwrap_err();
        assert!(e.to_string().contains("line 2: expected 3 numbers"), "{e}");
        let e = load_point_cloud(temp("word.xyz", b"0 0 zero\n")).unwrap_err();
        assert!(e.to_string().contains("\"zero\" is not a number"), "{e}");
        let e = load_point_cloud(temp("empty.xyz", b"# nothing\n")).unwrap_err();
        assert!(e.to_string().contains("empty"), "{e}");
        let e = load_point_cloud(temp("mm.xyz", b"0 0 0\n80 0 0\n")).unwrap_err();
        assert!(e.to_string().contains("millimetres"), "{e}");
        let e = load_point_cloud(temp("bad.npy", b"not an npy")).unwrap_err();
        assert!(e.to_string().contains("bad.npy"), "{e}");
        let e = load_point_cloud(temp("c.las", b"")).unwrap_err();
        assert!(e.to_string().contains("unsupported extension"), "{e}");
        let missing = std::env::temp_dir().join("geom-cloud-missing/none.xyz");
        let e = load_point_cloud(&missing).unwrap_err();
        assert!(e.to_string().contains("none.xyz"), "{e}");
    }

    #[test]
    fn resampling_keeps_points_and_refuses_tiny_clouds() {
        let pts: Vec<Vec3> = (0..300).map(|i| [i as f64 * 1e-3, 0.0, 0.0]).collect();
        let cloud = PointCloud::new("line", pts.clone()).unwrap();
        let up = cloud.resample(2048, 1).unwrap();
        assert_eq!(up.len(), 2048);
        assert!(pts.iter().all(|p| up.contains(p)), "every point kept once");
        assert_eq!(up, cloud.resample(2048, 1).unwrap(), "deterministic");
        let down = cloud.resample(100, 2).unwrap();
        let mut unique = down.clone();
        unique.sort_by(|a, b| a[0].total_cmp(&b[0]));
        unique.dedup();
        assert_eq!(unique.len(), 100, "a subset without replacement");
        let tiny = PointCloud::new("tiny", pts[..100].to_vec()).unwrap();
        let e = tiny.resample(2048, 0).unwrap_err();
        assert!(e.to_string().contains("100 points is too few"), "{e}");
    }

    #[test]
    fn a_single_view_sees_the_near_half_of_a_sphere() {
        let sphere = sphere_mesh(0.05, 48).unwrap();
        let view = [0.0, 0.0, 1.0];
        let pts = single_view_cloud(&sphere, view, 1000, 0.003, 3).unwrap();
        assert!(pts.len() > 300, "{} visible", pts.len());
        let far = pts.iter().filter(|p| p[2] > 0.01).count();
        assert_eq!(
            far, 0,
            "points on the far side (z > 1 cm) are hidden from a camera looking along +z"
        );
        let near = pts.iter().filter(|p| p[2] < -0.01).count();
        assert!(near as f64 > 0.8 * pts.len() as f64);
        let cube = box_mesh([0.02, 0.02, 0.02]).unwrap();
        let face = single_view_cloud(&cube, [1.0, 0.0, 0.0], 500, 0.002, 4).unwrap();
        let behind: Vec<_> = face.iter().filter(|p| p[0] > -0.02 + 0.0025).collect();
        assert!(
            behind.is_empty(),
            "only the x = -2 cm face is visible: {behind:?}"
        );
    }
}
