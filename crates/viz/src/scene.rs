//! A scene: triangle meshes, each with one colour, in world coordinates (metres).

use geom::vec3::Vec3;
use geom::{Aabb, Mesh};

use crate::colour::Rgb;
use crate::error::{Result, VizError};

/// One coloured triangle mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneMesh {
    name: String,
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    colour: Rgb,
}

impl SceneMesh {
    /// A mesh from positions and triangles; refuses non-finite positions and out-of-range indices.
    pub fn new(
        name: impl Into<String>,
        positions: Vec<Vec3>,
        triangles: Vec<[u32; 3]>,
        colour: Rgb,
    ) -> Result<Self> {
        let name = name.into();
        if let Some(i) = positions
            .iter()
            .position(|p| p.iter().any(|c| !c.is_finite()))
        {
            return Err(VizError::SceneMesh {
                name,
                message: format!("vertex {i} is not finite: {:?}", positions[i]),
            });
        }
        if let Some(t) = triangles
            .iter()
            .position(|t| t.iter().any(|&v| v as usize >= positions.len()))
        {
            return Err(VizError::SceneMesh {
                name,
                message: format!(
                    "triangle {t} refers to a vertex beyond the {} given",
                    positions.len()
                ),
            });
        }
        Ok(SceneMesh {
            name,
            positions,
            triangles,
            colour,
        })
    }

    /// A validated [`geom::Mesh`] with a colour.
    pub fn from_mesh(mesh: &Mesh, colour: Rgb) -> Self {
        SceneMesh {
            name: mesh.name().to_string(),
            positions: mesh.vertices().to_vec(),
            triangles: mesh.triangles().to_vec(),
            colour,
        }
    }

    /// The mesh's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Triangles as vertex indices.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The base colour.
    pub fn colour(&self) -> Rgb {
        self.colour
    }

    /// The box around the vertices that triangles use.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::empty();
        for t in &self.triangles {
            for &v in t {
                b.grow(self.positions[v as usize]);
            }
        }
        b
    }
}

/// Meshes drawn together.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    meshes: Vec<SceneMesh>,
}

impl Scene {
    /// An empty scene.
    pub fn new() -> Self {
        Scene::default()
    }

    /// Adds a mesh.
    pub fn push(&mut self, mesh: SceneMesh) {
        self.meshes.push(mesh);
    }

    /// The meshes in the order added.
    pub fn meshes(&self) -> &[SceneMesh] {
        &self.meshes
    }

    /// The box around every mesh's triangles; `None` when the scene has no triangle.
    pub fn bounds(&self) -> Option<Aabb> {
        let mut b = Aabb::empty();
        let mut any = false;
        for m in self.meshes.iter().filter(|m| !m.triangles.is_empty()) {
            let mb = m.bounds();
            b.grow(mb.min);
            b.grow(mb.max);
            any = true;
        }
        any.then_some(b)
    }
}
