//! A hand model: kinematic tree, per-link visual and collision geometry, link surface points,
//! and batched forward kinematics of grasps `[t, r6, q]`.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use geom::vec3::Vec3;
use geom::{sample_surface, Mesh, MeshValidation};
use rayon::prelude::*;

use crate::error::{HandError, Result};
use crate::geometry::{merge_link_meshes, LinkGeometry, Shape};
use crate::kinematics::KinematicTree;
use crate::limits::JointLimits;
use crate::pose::Pose;
use crate::real::Real;
use crate::rotation::{rot6d_to_matrix, Rot6dDecoding};
use crate::urdf::{Geometry, Urdf};

/// Surface points per link by default (GenDexGrasp / Scene-Diffuser use 64).
pub const DEFAULT_POINTS_PER_LINK: usize = 64;

/// Axis convention of the mesh files a URDF references.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MeshAxes {
    /// Vertices are used as written (then scaled by the URDF's `scale`).
    #[default]
    AsIs,
    /// Y-up files (sr_grasp_description): each vertex becomes `(x, -z, y)` before scaling, a +90° turn
    /// about x, as GenDexGrasp's HandModel does.
    YUp,
}

/// How a hand model is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandOptions {
    /// Surface points sampled per link that has visual geometry.
    pub points_per_link: usize,
    /// Seed of the surface sampling (link `l` uses `seed + l`).
    pub seed: u64,
    /// Axis convention of referenced mesh files.
    pub mesh_axes: MeshAxes,
    /// 6D rotation decoding used by every grasp evaluation.
    pub decoding: Rot6dDecoding,
}

impl Default for HandOptions {
    fn default() -> Self {
        HandOptions {
            points_per_link: DEFAULT_POINTS_PER_LINK,
            seed: 0,
            mesh_axes: MeshAxes::AsIs,
            decoding: Rot6dDecoding::Symmetric,
        }
    }
}

/// A point fixed in a link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkPoint {
    /// Link index (depth-first order, see [`KinematicTree::links`]).
    pub link: usize,
    /// Coordinates in the link frame (metres).
    pub local: Vec3,
}

/// Points sampled on the links' visual geometry, with unit outward normals, in link frames.
#[derive(Debug, Clone, PartialEq)]
pub struct HandSurface {
    pub points: Vec<LinkPoint>,
    pub normals: Vec<Vec3>,
}

/// Surface points and normals of a batch of grasps, row-major `[B, P]`, in the object frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceBatch<T> {
    pub points: Vec<[T; 3]>,
    pub normals: Vec<[T; 3]>,
    /// `P`, points per grasp.
    pub points_per_grasp: usize,
}

/// A hand: kinematics, geometry and surface samples. Immutable and `Sync`: share it across threads.
#[derive(Debug, Clone)]
pub struct HandModel {
    name: String,
    tree: KinematicTree,
    visual: Vec<Vec<LinkGeometry>>,
    collision: Vec<Vec<LinkGeometry>>,
    surface: HandSurface,
    limits: JointLimits,
    decoding: Rot6dDecoding,
    /// For each link, the coordinates of the actuated joints from the root down to it.
    link_dofs: Vec<Vec<usize>>,
}

impl HandModel {
    /// Loads a URDF file and every mesh it references.
    pub fn from_urdf_file(path: impl AsRef<Path>, options: &HandOptions) -> Result<Self> {
        Self::from_urdf(&Urdf::from_file(path)?, options)
    }

    /// Builds a model from a parsed URDF, loading referenced meshes relative to its directory.
    pub fn from_urdf(urdf: &Urdf, options: &HandOptions) -> Result<Self> {
        let tree = KinematicTree::from_urdf(urdf)?;
        let mut meshes: HashMap<(std::path::PathBuf, [u64; 3]), Arc<Mesh>> = HashMap::new();
        let mut convert = |elements: &[crate::urdf::GeometryElement]| -> Result<Vec<LinkGeometry>> {
            elements
                .iter()
                .map(|e| {
                    let shape = match &e.geometry {
                        Geometry::Box { size } => Shape::Box {
                            half_extents: size.map(|s| s / 2.0),
                        },
                        Geometry::Cylinder { radius, length } => Shape::Cylinder {
                            radius: *radius,
                            length: *length,
                        },
                        Geometry::Capsule { radius, length } => Shape::Capsule {
                            radius: *radius,
                            length: *length,
                        },
                        Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
                        Geometry::Mesh { filename, scale } => {
                            let path = urdf.resolve_mesh_path(filename)?;
                            let key = (path.clone(), scale.map(f64::to_bits));
                            let mesh = match meshes.get(&key) {
                                Some(m) => m.clone(),
                                None => {
                                    let m = Arc::new(load_link_mesh(
                                        urdf,
                                        &path,
                                        *scale,
                                        options.mesh_axes,
                                    )?);
                                    meshes.insert(key, m.clone());
                                    m
                                }
                            };
                            Shape::Mesh { path, mesh }
                        }
                    };
                    Ok(LinkGeometry {
                        origin: e.origin,
                        shape,
                    })
                })
                .collect()
        };
        let mut visual = Vec::new();
        let mut collision = Vec::new();
        for link in tree.links() {
            let u = urdf
                .links
                .iter()
                .find(|l| l.name == link.name)
                .ok_or_else(|| {
                    HandError::urdf(&urdf.source, format!("link {:?} vanished", link.name))
                })?;
            visual.push(convert(&u.visuals)?);
            collision.push(convert(&u.collisions)?);
        }
        Self::assemble(urdf.name.clone(), tree, visual, collision, options)
    }

    /// Builds a model from a tree and per-link geometry (indexed like `tree.links()`), sampling the surface.
    pub fn assemble(
        name: String,
        tree: KinematicTree,
        visual: Vec<Vec<LinkGeometry>>,
        collision: Vec<Vec<LinkGeometry>>,
        options: &HandOptions,
    ) -> Result<Self> {
        let n = tree.links().len();
        if visual.len() != n || collision.len() != n {
            return Err(HandError::shape(
                name,
                format!("geometry lists for {n} links"),
                format!("{} visual, {} collision", visual.len(), collision.len()),
            ));
        }
        let mut surface = HandSurface {
            points: Vec::new(),
            normals: Vec::new(),
        };
        for (l, parts) in visual.iter().enumerate() {
            let Some(mesh) = merge_link_meshes(&tree.links()[l].name, parts)? else {
                continue;
            };
            let s = sample_surface(
                &mesh,
                options.points_per_link,
                options.seed.wrapping_add(l as u64),
            );
            surface
                .points
                .extend(s.points.iter().map(|&p| LinkPoint { link: l, local: p }));
            surface.normals.extend(s.normals);
        }
        let limits = JointLimits {
            lower: (0..tree.dof())
                .map(|i| tree.dof_joint(i).limits.map_or(f64::NEG_INFINITY, |l| l.0))
                .collect(),
            upper: (0..tree.dof())
                .map(|i| tree.dof_joint(i).limits.map_or(f64::INFINITY, |l| l.1))
                .collect(),
        };
        let mut link_dofs: Vec<Vec<usize>> = vec![Vec::new(); n];
        for joint in tree.joints() {
            let mut dofs = link_dofs[joint.parent].clone();
            dofs.extend(joint.dof);
            link_dofs[joint.child] = dofs;
        }
        Ok(HandModel {
            name,
            tree,
            visual,
            collision,
            surface,
            limits,
            decoding: options.decoding,
            link_dofs,
        })
    }

    /// The robot's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The kinematic tree (links, joints with origins, axes, limits).
    pub fn tree(&self) -> &KinematicTree {
        &self.tree
    }

    /// Number of joint coordinates `n`.
    pub fn dof(&self) -> usize {
        self.tree.dof()
    }

    /// Length of a grasp vector, `9 + n`.
    pub fn grasp_dim(&self) -> usize {
        9 + self.tree.dof()
    }

    /// Actuated joint names in coordinate order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.tree.joint_names()
    }

    /// Joint limits in coordinate order.
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// The 6D decoding in use.
    pub fn decoding(&self) -> Rot6dDecoding {
        self.decoding
    }

    /// Index of a link by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.tree.link_index(name)
    }

    /// Visual geometry of link `l` in its frame.
    pub fn visual(&self, l: usize) -> &[LinkGeometry] {
        &self.visual[l]
    }

    /// Collision geometry of link `l` in its frame.
    pub fn collision(&self, l: usize) -> &[LinkGeometry] {
        &self.collision[l]
    }

    /// The sampled link surface points and normals (link frames).
    pub fn surface(&self) -> &HandSurface {
        &self.surface
    }

    /// Coordinates of the actuated joints between the root and link `l`.
    pub fn link_dofs(&self, l: usize) -> &[usize] {
        &self.link_dofs[l]
    }

    pub(crate) fn check_grasp(&self, g: &[f64]) -> Result<()> {
        if g.len() != self.grasp_dim() {
            return Err(HandError::shape(
                format!("grasp for {}", self.name),
                format!("{} floats [t 3, r6 6, q {}]", self.grasp_dim(), self.dof()),
                format!("{} floats", g.len()),
            ));
        }
        if let Some(i) = g.iter().position(|v| !v.is_finite()) {
            return Err(HandError::NonFinite {
                source_name: format!("grasp for {}", self.name),
                location: format!("index {i}"),
            });
        }
        Ok(())
    }

    pub(crate) fn check_batch(&self, len: usize) -> Result<usize> {
        let d = self.grasp_dim();
        if !len.is_multiple_of(d) {
            return Err(HandError::shape(
                format!("grasp batch for {}", self.name),
                format!("a multiple of {d} floats"),
                format!("{len} floats"),
            ));
        }
        Ok(len / d)
    }

    /// The root (hand base) pose in the object frame: `R = decode(r6)`, translation `t`.
    pub fn root_pose(&self, grasp: &[f64]) -> Result<Pose> {
        self.check_grasp(grasp)?;
        Ok(self.root_pose_unchecked(grasp))
    }

    pub(crate) fn root_pose_unchecked(&self, g: &[f64]) -> Pose {
        let r6 = [g[3], g[4], g[5], g[6], g[7], g[8]];
        Pose {
            rotation: rot6d_to_matrix(&r6, self.decoding),
            translation: [g[0], g[1], g[2]],
        }
    }

    /// Every link's pose in the object frame: `T_world,l = [R | t] · T_l(q)`.
    pub fn link_poses(&self, grasp: &[f64]) -> Result<Vec<Pose>> {
        self.check_grasp(grasp)?;
        Ok(self.link_poses_unchecked(grasp))
    }

    fn link_poses_unchecked(&self, g: &[f64]) -> Vec<Pose> {
        let root = self.root_pose_unchecked(g);
        self.tree
            .link_poses(&g[9..])
            .iter()
            .map(|p| root.compose(p))
            .collect()
    }

    /// Link poses for a flat batch `[B, 9 + n]`, row-major `[B, links]`, in parallel.
    pub fn link_poses_batch<T: Real>(&self, grasps: &[T]) -> Result<Vec<Pose>> {
        let b = self.check_batch(grasps.len())?;
        let d = self.grasp_dim();
        let per: Vec<Result<Vec<Pose>>> = (0..b)
            .into_par_iter()
            .map(|i| {
                let g: Vec<f64> = grasps[i * d..(i + 1) * d]
                    .iter()
                    .map(|v| v.to_f64())
                    .collect();
                self.link_poses(&g)
            })
            .collect();
        let mut out = Vec::with_capacity(b * self.tree.links().len());
        for p in per {
            out.extend(p?);
        }
        Ok(out)
    }

    /// Link-frame points mapped to the object frame for one grasp.
    pub fn transform_points(&self, grasp: &[f64], points: &[LinkPoint]) -> Result<Vec<Vec3>> {
        let poses = self.link_poses(grasp)?;
        Ok(points
            .iter()
            .map(|p| poses[p.link].apply(p.local))
            .collect())
    }

    /// Surface points and normals of every grasp of a flat batch `[B, 9 + n]`, in the object frame.
    pub fn surface_points_batch<T: Real>(&self, grasps: &[T]) -> Result<SurfaceBatch<T>> {
        let b = self.check_batch(grasps.len())?;
        let d = self.grasp_dim();
        let p = self.surface.points.len();
        let mut points = vec![[T::from_f64(0.0); 3]; b * p];
        let mut normals = vec![[T::from_f64(0.0); 3]; b * p];
        let results: Vec<Result<()>> = points
            .par_chunks_mut(p.max(1))
            .zip(normals.par_chunks_mut(p.max(1)))
            .enumerate()
            .map(|(i, (pts, nrm))| {
                let g: Vec<f64> = grasps[i * d..(i + 1) * d]
                    .iter()
                    .map(|v| v.to_f64())
                    .collect();
                let poses = self.link_poses(&g)?;
                for (k, (lp, n)) in self
                    .surface
                    .points
                    .iter()
                    .zip(&self.surface.normals)
                    .enumerate()
                {
                    let pose = &poses[lp.link];
                    pts[k] = pose.apply(lp.local).map(T::from_f64);
                    nrm[k] = pose.rotate(*n).map(T::from_f64);
                }
                Ok(())
            })
            .collect();
        results.into_iter().collect::<Result<()>>()?;
        Ok(SurfaceBatch {
            points,
            normals,
            points_per_grasp: p,
        })
    }
}

/// Loads a URDF-referenced mesh: raw vertices, axis convention, then the per-axis scale, validated in metres.
fn load_link_mesh(urdf: &Urdf, path: &Path, scale: Vec3, axes: MeshAxes) -> Result<Mesh> {
    if !path.is_file() {
        return Err(HandError::urdf(
            &urdf.source,
            format!("mesh file {} does not exist", path.display()),
        ));
    }
    let raw = geom::load_mesh_with(
        path,
        &MeshValidation {
            max_extent: f64::INFINITY,
            ..MeshValidation::default()
        },
    )?;
    Ok(raw.map_vertices(&MeshValidation::default(), |v| {
        let v = match axes {
            MeshAxes::AsIs => v,
            MeshAxes::YUp => [v[0], -v[2], v[1]],
        };
        [v[0] * scale[0], v[1] * scale[1], v[2] * scale[2]]
    })?)
}
