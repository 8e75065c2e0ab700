//! The hand as triangles: each link's geometry (visual, or collision where a link has no visual) is
//! triangulated once in its link frame ([`hand::LinkGeometry::to_link_mesh`]), optionally simplified, and
//! placed for a grasp by the link poses of forward kinematics, `x = T_world,l(g) · p`
//! ([`hand::HandModel::link_poses`]).

use geom::vec3::Vec3;
use hand::{HandModel, Pose};

use crate::colour::Rgb;
use crate::error::{Result, VizError};
use crate::scene::SceneMesh;
use geom::cluster_vertices;

/// One link's triangles in its own frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkMesh {
    /// Index of the link in the hand's kinematic tree.
    pub link: usize,
    /// The link's name.
    pub name: String,
    /// Vertices in the link frame (metres).
    pub positions: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

/// The triangulated links of one hand (links without geometry are left out).
#[derive(Debug, Clone, PartialEq)]
pub struct HandMeshes {
    hand: String,
    link_count: usize,
    links: Vec<LinkMesh>,
}

impl HandMeshes {
    /// Triangulates every link of `hand`; with `max_triangles_per_link`, links above that budget are
    /// simplified by vertex clustering ([`geom::cluster_vertices`]).
    pub fn new(hand: &HandModel, max_triangles_per_link: Option<usize>) -> Result<Self> {
        let tree_links = hand.tree().links();
        let mut links = Vec::new();
        for (l, link) in tree_links.iter().enumerate() {
            let parts = if hand.visual(l).is_empty() {
                hand.collision(l)
            } else {
                hand.visual(l)
            };
            let mut positions = Vec::new();
            let mut triangles = Vec::new();
            for part in parts {
                let m = part.to_link_mesh()?;
                let base = positions.len() as u32;
                positions.extend_from_slice(m.vertices());
                triangles.extend(m.triangles().iter().map(|t| t.map(|i| i + base)));
            }
            if triangles.is_empty() {
                continue;
            }
            if let Some(budget) = max_triangles_per_link {
                let soup = cluster_vertices(&positions, &triangles, budget);
                positions = soup.positions;
                triangles = soup.triangles;
            }
            links.push(LinkMesh {
                link: l,
                name: link.name.clone(),
                positions,
                triangles,
            });
        }
        Ok(HandMeshes {
            hand: hand.name().to_string(),
            link_count: tree_links.len(),
            links,
        })
    }

    /// The links that have geometry, in tree order.
    pub fn links(&self) -> &[LinkMesh] {
        &self.links
    }

    /// Triangles over all links.
    pub fn triangle_count(&self) -> usize {
        self.links.iter().map(|l| l.triangles.len()).sum()
    }

    /// Every link's pose in the object frame for `grasp` (the `index`-th, named in errors).
    pub fn link_poses(&self, hand: &HandModel, grasp: &[f64], index: usize) -> Result<Vec<Pose>> {
        if hand.name() != self.hand || hand.tree().links().len() != self.link_count {
            return Err(VizError::invalid(format!(
                "link meshes of hand {:?} ({} links) used with hand {:?} ({} links)",
                self.hand,
                self.link_count,
                hand.name(),
                hand.tree().links().len()
            )));
        }
        hand.link_poses(grasp).map_err(|e| VizError::Grasp {
            index,
            message: e.to_string(),
        })
    }

    /// The whole hand posed by `grasp` as one mesh in the object frame.
    pub fn posed(
        &self,
        hand: &HandModel,
        grasp: &[f64],
        index: usize,
        colour: Rgb,
    ) -> Result<SceneMesh> {
        let poses = self.link_poses(hand, grasp, index)?;
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for link in &self.links {
            let pose = &poses[link.link];
            let base = positions.len() as u32;
            positions.extend(link.positions.iter().map(|&p| pose.apply(p)));
            triangles.extend(link.triangles.iter().map(|t| t.map(|i| i + base)));
        }
        SceneMesh::new(
            format!("{} grasp {index}", self.hand),
            positions,
            triangles,
            colour,
        )
    }
}
