//! Mesh files: STL (binary and ASCII), Wavefront OBJ and PLY (ASCII and binary), chosen by extension.

use std::fs;
use std::io::Cursor;
use std::path::Path;

use crate::error::{GeomError, Result};
use crate::mesh::{Mesh, MeshValidation};
use crate::vec3::Vec3;

/// Loads a mesh with the default [`MeshValidation`] (objects: at most 10 m across, degenerate triangles dropped).
pub fn load_mesh(path: impl AsRef<Path>) -> Result<Mesh> {
    load_mesh_with(path, &MeshValidation::default())
}

/// Loads a mesh, choosing the format from the extension (`.stl`, `.obj`, `.ply`, case-insensitive),
/// and validates it; every error names the file.
pub fn load_mesh_with(path: impl AsRef<Path>, validation: &MeshValidation) -> Result<Mesh> {
    let path = path.as_ref();
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let (vertices, triangles) = match extension.as_str() {
        "stl" => {
            let bytes = fs::read(path).map_err(|e| GeomError::io(path, "cannot read", e))?;
            read_stl(path, &bytes)?
        }
        "obj" => read_obj(path)?,
        "ply" => read_ply(path)?,
        _ => {
            return Err(GeomError::UnsupportedFormat {
                path: path.to_path_buf(),
                extension,
            })
        }
    };
    Mesh::with_validation(path.display().to_string(), vertices, triangles, validation)
}

type Soup = (Vec<Vec3>, Vec<[u32; 3]>);

/// Parses the bytes of an STL file (binary or ASCII, as [`load_mesh_with`] reads it) and validates the
/// mesh; `name` stands for the file in the mesh's name and in errors.
pub fn parse_stl(name: &str, bytes: &[u8], validation: &MeshValidation) -> Result<Mesh> {
    let (vertices, triangles) = read_stl(Path::new(name), bytes)?;
    Mesh::with_validation(name.to_string(), vertices, triangles, validation)
}

/// Binary STL when the size is exactly `84 + 50 n` for the header's count `n`, ASCII when the file
/// starts with `solid` (and is not such a binary); anything else is reported as truncated or not an STL.
fn read_stl(path: &Path, bytes: &[u8]) -> Result<Soup> {
    let binary_count = (bytes.len() >= 84)
        .then(|| u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize);
    if let Some(n) = binary_count.filter(|&n| bytes.len() as u64 == 84 + 50 * n as u64) {
        return Ok(read_binary_stl(&bytes[84..], n));
    }
    if bytes.starts_with(b"solid") {
        let mesh = stl_io::read_stl(&mut Cursor::new(bytes))
            .map_err(|e| GeomError::malformed(path, "ASCII STL", e.to_string()))?;
        let vertices = mesh
            .vertices
            .iter()
            .map(|v| [v[0] as f64, v[1] as f64, v[2] as f64])
            .collect();
        let triangles = mesh
            .faces
            .iter()
            .map(|f| {
                [
                    f.vertices[0] as u32,
                    f.vertices[1] as u32,
                    f.vertices[2] as u32,
                ]
            })
            .collect();
        return Ok((vertices, triangles));
    }
    Err(GeomError::malformed(
        path,
        "STL",
        match binary_count {
            Some(n) => format!(
                "binary header announces {n} triangles ({} bytes) but the file has {} bytes (truncated or not an STL)",
                84 + 50 * n as u64,
                bytes.len()
            ),
            None => format!(
                "{} bytes is shorter than a binary STL header (84 bytes) and the file does not start with \"solid\"",
                bytes.len()
            ),
        },
    ))
}

/// Each record: normal (ignored; the winding defines it), three vertices, attribute count; 50 bytes.
fn read_binary_stl(records: &[u8], n: usize) -> Soup {
    let f = |o: usize| {
        f32::from_le_bytes([records[o], records[o + 1], records[o + 2], records[o + 3]]) as f64
    };
    let mut vertices = Vec::with_capacity(3 * n);
    let mut triangles = Vec::with_capacity(n);
    for t in 0..n {
        let base = 50 * t + 12;
        for k in 0..3 {
            let o = base + 12 * k;
            vertices.push([f(o), f(o + 4), f(o + 8)]);
        }
        let i = 3 * t as u32;
        triangles.push([i, i + 1, i + 2]);
    }
    (vertices, triangles)
}

/// All models of the OBJ, triangulated, concatenated; materials are not read.
fn read_obj(path: &Path) -> Result<Soup> {
    let bytes = fs::read(path).map_err(|e| GeomError::io(path, "cannot read", e))?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj_buf(&mut Cursor::new(bytes), &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| GeomError::malformed(path, "OBJ", e.to_string()))?;
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for model in models {
        let m = model.mesh;
        let base = vertices.len() as u32;
        vertices.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]),
        );
        if m.indices.len() % 3 != 0 {
            return Err(GeomError::malformed(
                path,
                "OBJ",
                format!(
                    "model {:?} has {} indices, not a multiple of 3",
                    model.name,
                    m.indices.len()
                ),
            ));
        }
        triangles.extend(
            m.indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    Ok((vertices, triangles))
}

/// `vertex` elements with `x y z`, `face` elements with a `vertex_indices` (or `vertex_index`) list;
/// polygons are fanned into triangles.
fn read_ply(path: &Path) -> Result<Soup> {
    use ply_rs_bw::ply::Property;
    let bytes = fs::read(path).map_err(|e| GeomError::io(path, "cannot read", e))?;
    let parser = ply_rs_bw::parser::Parser::<ply_rs_bw::ply::DefaultElement>::new();
    let ply = parser
        .read_ply(&mut Cursor::new(bytes))
        .map_err(|e| GeomError::malformed(path, "PLY", e.to_string()))?;
    let scalar = |p: &Property| -> Option<f64> {
        Some(match *p {
            Property::Char(v) => v as f64,
            Property::UChar(v) => v as f64,
            Property::Short(v) => v as f64,
            Property::UShort(v) => v as f64,
            Property::Int(v) => v as f64,
            Property::UInt(v) => v as f64,
            Property::Float(v) => v as f64,
            Property::Double(v) => v,
            _ => return None,
        })
    };
    let list = |p: &Property| -> Option<Vec<i64>> {
        Some(match p {
            Property::ListChar(v) => v.iter().map(|&x| x as i64).collect(),
            Property::ListUChar(v) => v.iter().map(|&x| x as i64).collect(),
            Property::ListShort(v) => v.iter().map(|&x| x as i64).collect(),
            Property::ListUShort(v) => v.iter().map(|&x| x as i64).collect(),
            Property::ListInt(v) => v.iter().map(|&x| x as i64).collect(),
            Property::ListUInt(v) => v.iter().map(|&x| x as i64).collect(),
            _ => return None,
        })
    };
    let bad = |m: String| GeomError::malformed(path, "PLY", m);
    let vertex_elements = ply
        .payload
        .get("vertex")
        .ok_or_else(|| bad("no \"vertex\" element".into()))?;
    let mut vertices = Vec::with_capacity(vertex_elements.len());
    for (i, v) in vertex_elements.iter().enumerate() {
        let mut p = [0.0; 3];
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            p[k] = v
                .get(*axis)
                .and_then(scalar)
                .ok_or_else(|| bad(format!("vertex {i} has no numeric property {axis:?}")))?;
        }
        vertices.push(p);
    }
    let faces = ply
        .payload
        .get("face")
        .ok_or_else(|| bad("no \"face\" element".into()))?;
    let mut triangles = Vec::with_capacity(faces.len());
    for (i, f) in faces.iter().enumerate() {
        let idx = f
            .get("vertex_indices")
            .or_else(|| f.get("vertex_index"))
            .and_then(list)
            .ok_or_else(|| bad(format!("face {i} has no integer list \"vertex_indices\"")))?;
        if idx.len() < 3 || idx.iter().any(|&x| x < 0 || x > u32::MAX as i64) {
            return Err(bad(format!("face {i} has invalid vertex indices {idx:?}")));
        }
        for k in 1..idx.len() - 1 {
            triangles.push([idx[0] as u32, idx[k] as u32, idx[k + 1] as u32]);
        }
    }
    Ok((vertices, triangles))
}

/// Writes a binary STL (for tests and exports), atomically.
pub fn write_binary_stl(path: impl AsRef<Path>, mesh: &Mesh) -> Result<()> {
    let mut out = vec![0u8; 80];
    out.extend_from_slice(&(mesh.triangles().len() as u32).to_le_bytes());
    for t in 0..mesh.triangles().len() {
        let n = mesh.face_normal(t);
        for c in n {
            out.extend_from_slice(&(c as f32).to_le_bytes());
        }
        for v in mesh.triangle(t) {
            for c in v {
                out.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    crate::atomic::write_atomic(path.as_ref(), &out)
}
