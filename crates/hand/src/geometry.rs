//! Link geometry in the link frame: URDF primitives and meshes.

use std::path::PathBuf;
use std::sync::Arc;

use geom::vec3::Vec3;
use geom::{primitives, Mesh, MeshValidation};

use crate::error::Result;
use crate::pose::Pose;

/// Segments around the axis when a curved primitive is triangulated for sampling.
const SEGMENTS: usize = 32;

/// A shape in its own frame: primitives are centred, cylinders and capsules along z.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    Box {
        half_extents: Vec3,
    },
    Cylinder {
        radius: f64,
        length: f64,
    },
    /// A cylinder of `length` between the centres of two hemispheres of `radius`.
    Capsule {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// A triangle mesh in metres (scale and axis conventions already applied), with the file it came from.
    Mesh {
        path: PathBuf,
        mesh: Arc<Mesh>,
    },
}

impl Shape {
    /// A triangulation of the shape in its own frame (meshes are returned as they are).
    pub fn to_mesh(&self) -> Result<Mesh> {
        Ok(match self {
            Shape::Box { half_extents } => primitives::box_mesh(*half_extents)?,
            Shape::Cylinder { radius, length } => {
                primitives::cylinder_mesh(*radius, *length, SEGMENTS)?
            }
            Shape::Capsule { radius, length } => {
                primitives::capsule_mesh(*radius, *length, SEGMENTS)?
            }
            Shape::Sphere { radius } => primitives::sphere_mesh(*radius, SEGMENTS)?,
            Shape::Mesh { mesh, .. } => (**mesh).clone(),
        })
    }
}

/// A shape placed at `origin` in a link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkGeometry {
    pub origin: Pose,
    pub shape: Shape,
}

impl LinkGeometry {
    /// The shape's triangulation expressed in the link frame.
    pub fn to_link_mesh(&self) -> Result<Mesh> {
        let m = self.shape.to_mesh()?;
        Ok(m.map_vertices(&MeshValidation::default(), |p| self.origin.apply(p))?)
    }
}

/// Concatenates the link-frame triangulations of several geometries into one mesh.
pub fn merge_link_meshes(name: &str, parts: &[LinkGeometry]) -> Result<Option<Mesh>> {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for part in parts {
        let m = part.to_link_mesh()?;
        let base = vertices.len() as u32;
        vertices.extend_from_slice(m.vertices());
        triangles.extend(m.triangles().iter().map(|t| t.map(|i| i + base)));
    }
    if triangles.is_empty() {
        return Ok(None);
    }
    Ok(Some(Mesh::new(name, vertices, triangles)?))
}
