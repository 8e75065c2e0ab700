//! The object under test: its mesh (for volume, distances and penetration) and the convex
//! decomposition that is its collision shape, computed once per mesh and cached (in memory, and on disk
//! when a cache folder is given).
//!
//! A mesh whose convex hull exceeds its volume by less than [`CONVEX_TOLERANCE`] is its own hull (one
//! part); otherwise VHACD (parry, voxel resolution [`VHACD_RESOLUTION`], concavity
//! [`VHACD_CONCAVITY`]) splits it, and each part's exact hull of the mesh vertices it covers is kept.
//!
//! Every part is then reduced to at most [`MAX_HULL_VERTICES`] of its hull's vertices (farthest-point
//! sampling, so the kept ones spread over the whole surface), as the anchor's VHACD does
//! (`max_num_vertices_per_ch`, default 64; PhysX's cooking also caps a convex at 255 vertices). This
//! is a correctness matter, not only speed: parry's `ConvexPolyhedron` built from a hull of tens of
//! thousands of vertices is silently broken. The apple's one hull (24,480 vertices) came out with a
//! volume of 5.8e-6 m^3 instead of 2.4e-4 m^3 from the STL's unwelded points (3.6e-8 m^3), so the
//! object was 6,700 times too light and `isaac`'s 5000 x volume push accelerated it at 3,400 m/s^2
//! instead of 0.5: every grasp "failed" by hundreds of metres. Each part's polyhedron volume is
//! therefore checked against the divergence-theorem volume of its hull triangles
//! ([`HULL_VOLUME_TOLERANCE`]).
//!
//! A part that fails that check is repaired, not refused, when it can be (`repair_part`). The cause
//! is parry's `ConvexPolyhedron::from_convex_mesh`: it merges every pair of adjacent hull triangles
//! whose normals differ by less than `acos(1 - sqrt(f32::EPSILON))` (about 1.5 degrees) into one face,
//! transitively, and its mass properties come from a fan over each merged face's contour
//! (`to_trimesh`). On the nearly flat, scan-noisy sides of a box (ycb+cracker_box, gelatin_box,
//! pudding_box, sponge, wood_block) and on smooth slender parts (the handle of ycb+pitcher_base, a
//! 1.7 mm thick sliver of contactdb+toothpaste), the merged "faces" are not planar (by up to about
//! 1 mm) and their contours are not simple (they pass through a vertex twice), so the fan counts some
//! area twice or with the wrong sign: the polyhedron's volume came out 7-18% above its hull's on the
//! boxes, which no convex part can have, and 6-11% below on the other two. The hull itself (the
//! support map that GJK uses) is right; the polyhedron's face structure and mass are not. The repair
//! removes, one at a time, the vertex whose removal keeps the part closest to its original hull
//! (volume given up plus the remaining polyhedron's volume error) until parry's polyhedron passes the
//! same check; a part that would first give up more than [`REPAIR_MAX_VOLUME_LOSS`] of its hull is
//! refused as before. Removing one vertex (at most 0.03% of the part's volume) fixes each box part
//! and the pitcher's (the polyhedron is then within 0.4% of its hull); the toothpaste's sliver loses
//! 16 of its 64 vertices (1.6% of its volume; polyhedron within 4.9%), a mass deficit of 0.013% of
//! the object.
//!
//! VHACD voxelises the mesh and flood-fills its outside, so an open mesh can leak: the parts of
//! contactdb+piggy_bank (a 4 cm opening underneath and a coin slot) were a shell holding 19% of its
//! volume (one shell piece also failed the polyhedron check). When the parts hold less than
//! [`MIN_PARTS_VOLUME`] of the mesh's volume, the mesh's holes are closed for the voxelisation
//! (`close_holes`) and VHACD runs again.
//!
//! Neither step touches a mesh that decomposed before they existed (its parts pass the check and
//! hold at least 99.7% of its volume), so those decompositions are unchanged, bit for bit, and so is
//! the cache key.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use geom::{Aabb, Mesh, MeshQuery};
use rapier3d::math::{Pose, Vector};
use rapier3d::parry::transformation::vhacd::{VHACDParameters, VHACD};
use rapier3d::parry::transformation::{convex_hull, try_convex_hull};
use rapier3d::prelude::SharedShape;

use crate::convert::vector;
use crate::error::{Result, SimError};
use crate::frame::SceneFrame;

/// Hull volume excess below which a mesh is treated as convex.
pub const CONVEX_TOLERANCE: f64 = 0.01;
/// VHACD voxel resolution.
pub const VHACD_RESOLUTION: u32 = 64;
/// VHACD concavity bound.
pub const VHACD_CONCAVITY: f32 = 0.005;

/// Most vertices kept per convex part (VHACD's `max_num_vertices_per_ch` default).
pub const MAX_HULL_VERTICES: usize = 64;
/// Largest relative difference allowed between a part's collision-shape volume and the volume of its
/// hull triangles. The check exists to catch gross failures of the polyhedron (the factor 6,700 above);
/// thin parts legitimately differ by about a percent (contactdb+cell_phone: 1.3%, from parry's f32 hull
/// of a flat point set), so the bound is 5%.
pub const HULL_VOLUME_TOLERANCE: f64 = 0.05;
/// Largest share of a part's hull volume that the repair (`repair_part`) may give up: the same 5%
/// bound, so the repaired part stays as close to the true part as the check asks of its polyhedron.
pub const REPAIR_MAX_VOLUME_LOSS: f64 = 0.05;

/// Smallest share of the mesh's volume that VHACD's parts must hold. Below it the voxel flood fill
/// leaked through holes of an open mesh and the parts are a shell: contactdb+piggy_bank (a 4 cm
/// opening underneath and its coin slot) came out as 51 shell pieces holding 19% of its volume. Its
/// holes are then closed for the voxelisation (`close_holes`) and VHACD runs again (16 parts, 106%).
/// Every other MultiDex object that VHACD decomposes holds at least 99.7%, open ones included
/// (contactdb+flashlight, stapler, train, toothpaste), so half is far from both.
pub const MIN_PARTS_VOLUME: f64 = 0.5;

/// Smallest hull volume (m^3) of a usable object (a 1 mm cube).
pub const MIN_VOLUME: f64 = 1e-9;

const CACHE_MAGIC: &[u8; 8] = b"GGCDv2\0\0";

/// The convex parts of an object, each a point cloud whose hull is the part (object frame, metres).
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexDecomposition {
    pub parts: Vec<Vec<[f32; 3]>>,
}

impl ConvexDecomposition {
    /// Decomposes `mesh` (see the module docs). Fails when no part has a non-degenerate hull.
    pub fn compute(mesh: &Mesh) -> Result<Self> {
        let points: Vec<Vector> = mesh.vertices().iter().map(|&v| vector(v)).collect();
        let fail = |reason: String| SimError::Decomposition {
            object: mesh.name().to_string(),
            reason,
        };
        let (hull_points, hull_triangles) = convex_hull(&points);
        let hull_volume = triangles_volume(&hull_points, &hull_triangles);
        let volume = mesh.volume().abs();
        if hull_volume.is_nan() || hull_volume <= MIN_VOLUME {
            return Err(fail(format!(
                "its convex hull has volume {hull_volume:.3e} m^3 (flat or degenerate mesh)"
            )));
        }
        let hulls = if hull_volume <= volume * (1.0 + CONVEX_TOLERANCE) {
            vec![(hull_points, hull_triangles)]
        } else {
            let hulls = vhacd(&points, mesh.triangles());
            let held =
                |h: &[ConvexHull]| h.iter().map(|(v, t)| triangles_volume(v, t)).sum::<f64>();
            if held(&hulls) >= MIN_PARTS_VOLUME * volume {
                hulls
            } else {
                // The voxel flood fill leaked through the mesh's holes and left a shell.
                let (closed_points, closed_triangles) = close_holes(mesh);
                let closed = vhacd(&closed_points, &closed_triangles);
                if held(&closed) < MIN_PARTS_VOLUME * volume {
                    return Err(fail(format!(
                        "VHACD's parts hold {:.3e} m^3 of the mesh's {volume:.3e} m^3 (open or \
                         inside-out mesh?)",
                        held(&hulls).max(held(&closed))
                    )));
                }
                closed
            }
        };
        let mut parts = Vec::with_capacity(hulls.len());
        for (vertices, triangles) in hulls {
            if triangles_volume(&vertices, &triangles) > 0.0 {
                parts.push(capped_hull(&vertices).map_err(fail)?);
            }
        }
        if parts.is_empty() {
            return Err(fail(
                "VHACD returned no part with a non-degenerate hull".into(),
            ));
        }
        Ok(ConvexDecomposition { parts })
    }

    /// The compound collision shape: one convex polyhedron per part.
    pub fn shape(&self) -> Result<SharedShape> {
        let parts: Vec<(Pose, SharedShape)> = self
            .parts
            .iter()
            .filter_map(|p| {
                let pts: Vec<Vector> = p.iter().map(|q| Vector::new(q[0], q[1], q[2])).collect();
                SharedShape::convex_hull(&pts).map(|s| (Pose::IDENTITY, s))
            })
            .collect();
        if parts.is_empty() {
            return Err(SimError::Decomposition {
                object: "cached decomposition".into(),
                reason: "no part has a non-degenerate hull".into(),
            });
        }
        Ok(SharedShape::compound(parts))
    }

    fn to_bytes(&self) -> Vec<u8> {
        let mut out = CACHE_MAGIC.to_vec();
        out.extend((self.parts.len() as u32).to_le_bytes());
        for p in &self.parts {
            out.extend((p.len() as u32).to_le_bytes());
            for q in p {
                for c in q {
                    out.extend(c.to_le_bytes());
                }
            }
        }
        out
    }

    fn from_bytes(bytes: &[u8]) -> Option<Self> {
        let rest = bytes.strip_prefix(CACHE_MAGIC.as_slice())?;
        let mut words = rest.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]);
        let n = u32::from_le_bytes(words.next()?) as usize;
        let mut parts = Vec::with_capacity(n.min(4096));
        for _ in 0..n {
            let m = u32::from_le_bytes(words.next()?) as usize;
            let mut part = Vec::with_capacity(m.min(1 << 20));
            for _ in 0..m {
                let mut q = [0f32; 3];
                for c in &mut q {
                    *c = f32::from_le_bytes(words.next()?);
                }
                part.push(q);
            }
            parts.push(part);
        }
        (words.next().is_none() && !parts.is_empty()).then_some(ConvexDecomposition { parts })
    }
}

/// Decompositions keyed by the mesh's content hash, shared by every evaluation in a process and, with
/// a folder, across processes (`<hash>.hulls`, written atomically; unreadable files are recomputed).
#[derive(Debug, Default)]
pub struct DecompositionCache {
    dir: Option<PathBuf>,
    memory: Mutex<HashMap<String, Arc<ConvexDecomposition>>>,
}

impl DecompositionCache {
    /// An in-memory cache.
    pub fn in_memory() -> Self {
        Self::default()
    }

    /// A cache that also persists in `dir`.
    pub fn with_dir(dir: impl Into<PathBuf>) -> Self {
        DecompositionCache {
            dir: Some(dir.into()),
            memory: Mutex::default(),
        }
    }

    /// The decomposition of `mesh`, computed on the first request.
    pub fn get(&self, mesh: &Mesh) -> Result<Arc<ConvexDecomposition>> {
        let key = format!(
            "{}-r{}-c{}-v{}",
            mesh.content_hash(),
            VHACD_RESOLUTION,
            VHACD_CONCAVITY,
            MAX_HULL_VERTICES
        );
        if let Some(d) = self.memory.lock().ok().and_then(|m| m.get(&key).cloned()) {
            return Ok(d);
        }
        let file = self.dir.as_ref().map(|d| d.join(format!("{key}.hulls")));
        let loaded = file
            .as_deref()
            .and_then(|f| std::fs::read(f).ok())
            .and_then(|b| ConvexDecomposition::from_bytes(&b));
        let decomposition = Arc::new(match loaded {
            Some(d) => d,
            None => {
                let d = ConvexDecomposition::compute(mesh)?;
                if let Some(f) = &file {
                    write_cache(f, &d.to_bytes())?;
                }
                d
            }
        });
        if let Ok(mut m) = self.memory.lock() {
            m.insert(key, decomposition.clone());
        }
        Ok(decomposition)
    }
}

/// A convex hull as parry returns it: vertices and outward triangles.
type ConvexHull = (Vec<Vector>, Vec<[u32; 3]>);

/// VHACD's parts of a mesh, each the exact hull of the mesh vertices it covers.
fn vhacd(points: &[Vector], triangles: &[[u32; 3]]) -> Vec<ConvexHull> {
    let params = VHACDParameters {
        resolution: VHACD_RESOLUTION,
        concavity: VHACD_CONCAVITY,
        ..VHACDParameters::default()
    };
    VHACD::decompose(&params, points, triangles, true).compute_exact_convex_hulls(points, triangles)
}

/// The mesh's points and triangles (as f32 points, the input of VHACD) with every hole closed: the
/// vertices are welded as [`Mesh::watertightness`] does (to 1e-8 m), the directed edges that no
/// triangle traverses the other way are grouped by connected boundary, and each group is closed by a
/// fan of triangles `(b, a, centroid)` over its edges `a -> b` (so the caps are oriented like the
/// mesh). Only the voxelisation needs the caps to be watertight; the mesh itself is not changed.
fn close_holes(mesh: &Mesh) -> (Vec<Vector>, Vec<[u32; 3]>) {
    let vertices = mesh.vertices();
    let mut weld: HashMap<[i64; 3], u32> = HashMap::new();
    let mut first = Vec::new(); // welded id -> its first vertex index
    let ids: Vec<u32> = vertices
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let next = weld.len() as u32;
            let id = *weld
                .entry(v.map(|c| (c * 1e8).round() as i64))
                .or_insert(next);
            if id == next {
                first.push(i as u32);
            }
            id
        })
        .collect();
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for t in mesh.triangles() {
        for k in 0..3 {
            let edge = (ids[t[k] as usize], ids[t[(k + 1) % 3] as usize]);
            *directed.entry(edge).or_insert(0) += 1;
        }
    }
    let mut boundary: Vec<(u32, u32)> = directed
        .iter()
        .filter(|&(&(a, b), &n)| n == 1 && !directed.contains_key(&(b, a)))
        .map(|(&e, _)| e)
        .collect();
    boundary.sort_unstable();
    let mut root: Vec<u32> = (0..first.len() as u32).collect();
    fn find(root: &mut [u32], mut x: u32) -> u32 {
        while root[x as usize] != x {
            root[x as usize] = root[root[x as usize] as usize];
            x = root[x as usize];
        }
        x
    }
    for &(a, b) in &boundary {
        let (ra, rb) = (find(&mut root, a), find(&mut root, b));
        root[ra.max(rb) as usize] = ra.min(rb);
    }
    let mut holes: std::collections::BTreeMap<u32, Vec<(u32, u32)>> = Default::default();
    for &(a, b) in &boundary {
        holes.entry(find(&mut root, a)).or_default().push((a, b));
    }
    let mut points: Vec<Vector> = vertices.iter().map(|&v| vector(v)).collect();
    let mut triangles = mesh.triangles().to_vec();
    for edges in holes.values() {
        let mut corners: Vec<u32> = edges.iter().flat_map(|&(a, b)| [a, b]).collect();
        corners.sort_unstable();
        corners.dedup();
        let mut centroid = [0.0; 3];
        for &c in &corners {
            let v = vertices[first[c as usize] as usize];
            for k in 0..3 {
                centroid[k] += v[k] / corners.len() as f64;
            }
        }
        let centre = points.len() as u32;
        points.push(vector(centroid));
        for &(a, b) in edges {
            triangles.push([first[b as usize], first[a as usize], centre]);
        }
    }
    (points, triangles)
}

/// The enclosed volume of a closed, outward-oriented triangle mesh (m^3).
fn triangles_volume(vertices: &[Vector], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| vertices[i as usize].as_dvec3());
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

/// The vertices of one convex part: those of its hull, at most [`MAX_HULL_VERTICES`] of them
/// (farthest-point sampled), after checking that the collision polyhedron they make has the volume of
/// their hull.
fn capped_hull(hull_vertices: &[Vector]) -> std::result::Result<Vec<[f32; 3]>, String> {
    let all: Vec<[f32; 3]> = hull_vertices.iter().map(|p| [p.x, p.y, p.z]).collect();
    let kept = if all.len() > MAX_HULL_VERTICES {
        let picked = geom::fps(&all, MAX_HULL_VERTICES, 0).map_err(|e| e.to_string())?;
        picked.into_iter().map(|i| all[i]).collect()
    } else {
        all
    };
    let points: Vec<Vector> = kept.iter().map(|q| Vector::new(q[0], q[1], q[2])).collect();
    let (v, t) = convex_hull(&points);
    let exact = triangles_volume(&v, &t);
    let shape = SharedShape::convex_hull(&points)
        .ok_or_else(|| "a part's vertices span no volume".to_string())?;
    let polyhedron = shape.mass_properties(1.0).mass() as f64;
    if (polyhedron - exact).abs() > HULL_VOLUME_TOLERANCE * exact {
        return repair_part(&points, exact)
            .map(|r| r.iter().map(|p| [p.x, p.y, p.z]).collect())
            .ok_or_else(|| {
                format!(
                    "a part's collision polyhedron has volume {polyhedron:.4e} m^3, its hull \
                     {exact:.4e} m^3 (no repair within {:.0}% of its volume)",
                    100.0 * REPAIR_MAX_VOLUME_LOSS
                )
            });
    }
    Ok(kept)
}

/// The divergence-theorem volume of the hull of `points` and the volume of parry's collision
/// polyhedron built from them; `None` when they span no volume.
fn part_volumes(points: &[Vector]) -> Option<(f64, f64)> {
    let (v, t) = try_convex_hull(points).ok()?;
    let exact = triangles_volume(&v, &t);
    let shape = SharedShape::convex_hull(points)?;
    Some((exact, shape.mass_properties(1.0).mass() as f64))
}

/// Repairs a part whose collision polyhedron disagrees with its hull (hull volume `volume`; see the
/// module docs): greedily removes the vertex whose removal minimises the volume given up plus the
/// remaining polyhedron's volume error, until the polyhedron passes [`HULL_VOLUME_TOLERANCE`].
/// `None` when that would give up more than [`REPAIR_MAX_VOLUME_LOSS`] of `volume` (or leave fewer
/// than 4 vertices). Deterministic: candidates are tried in order and the first best one is taken.
fn repair_part(points: &[Vector], volume: f64) -> Option<Vec<Vector>> {
    let mut kept = points.to_vec();
    while kept.len() > 4 {
        let mut best: Option<(f64, usize, f64, f64)> = None;
        for i in 0..kept.len() {
            let mut rest = kept.clone();
            rest.remove(i);
            let Some((exact, polyhedron)) = part_volumes(&rest) else {
                continue;
            };
            let cost = (volume - exact) + (polyhedron - exact).abs();
            if exact > 0.0 && cost.is_finite() && best.is_none_or(|b| cost < b.0) {
                best = Some((cost, i, exact, polyhedron));
            }
        }
        let (_, i, exact, polyhedron) = best?;
        if volume - exact > REPAIR_MAX_VOLUME_LOSS * volume {
            return None;
        }
        kept.remove(i);
        if (polyhedron - exact).abs() <= HULL_VOLUME_TOLERANCE * exact {
            return Some(kept);
        }
    }
    None
}

fn write_cache(path: &Path, bytes: &[u8]) -> Result<()> {
    geom::write_atomic(path, bytes).map_err(|e| SimError::Io {
        path: path.to_path_buf(),
        action: "cannot write the decomposition cache",
        message: e.to_string(),
    })
}

/// An object ready for simulation: its scene frame ([`crate::frame`]), and in that frame its mesh
/// (for volume, distances and penetration), distance queries and collision shape.
#[derive(Clone)]
pub struct ObjectModel {
    name: String,
    frame: SceneFrame,
    /// The mesh as given.
    mesh: Arc<Mesh>,
    scene_mesh: Arc<Mesh>,
    query: Arc<MeshQuery>,
    decomposition: Arc<ConvexDecomposition>,
    shape: SharedShape,
    volume: f64,
    bounds: Aabb,
}

impl std::fmt::Debug for ObjectModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ObjectModel")
            .field("name", &self.name)
            .field("parts", &self.decomposition.parts.len())
            .finish()
    }
}

impl ObjectModel {
    /// Prepares `mesh` (in any frame) under the name `name` (used in reports): maps it into its
    /// scene frame and decomposes it there through `cache`.
    pub fn new(name: impl Into<String>, mesh: Mesh, cache: &DecompositionCache) -> Result<Self> {
        let name = name.into();
        let frame = SceneFrame::of(&name, &mesh)?;
        let input = Arc::new(mesh);
        let mesh = frame.mesh(&input)?;
        let decomposition = cache.get(&mesh).map_err(|e| match e {
            SimError::Decomposition { reason, .. } => SimError::Decomposition {
                object: name.clone(),
                reason,
            },
            other => other,
        })?;
        let shape = decomposition.shape()?;
        Ok(ObjectModel {
            query: Arc::new(MeshQuery::new(&mesh)),
            volume: mesh.volume().abs(),
            bounds: mesh.bounds(),
            scene_mesh: Arc::new(mesh),
            mesh: input,
            name,
            frame,
            decomposition,
            shape,
        })
    }

    /// Loads a mesh file (STL, OBJ, PLY in metres) and prepares it.
    pub fn load(name: impl Into<String>, path: &Path, cache: &DecompositionCache) -> Result<Self> {
        let name = name.into();
        let mesh = geom::load_mesh(path).map_err(|source| SimError::Mesh {
            object: name.clone(),
            source,
        })?;
        Self::new(name, mesh, cache)
    }

    /// The name used in reports.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The scene frame: input coordinates to the coordinates of everything below.
    pub fn frame(&self) -> &SceneFrame {
        &self.frame
    }

    /// The mesh as given (the frame the grasps are written in).
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// The mesh in the scene frame.
    pub fn scene_mesh(&self) -> &Mesh {
        &self.scene_mesh
    }

    /// Exact distance queries on the mesh (scene frame).
    pub fn query(&self) -> &MeshQuery {
        &self.query
    }

    /// The enclosed volume of the mesh (m^3), which sizes the anchor's push force.
    pub fn mesh_volume(&self) -> f64 {
        self.volume
    }

    /// The mesh's axis-aligned bounding box in the scene frame.
    pub fn bounds(&self) -> &Aabb {
        &self.bounds
    }

    /// The convex decomposition (scene frame).
    pub fn decomposition(&self) -> &ConvexDecomposition {
        &self.decomposition
    }

    /// The collision shape (a compound of the decomposition's hulls, scene frame).
    pub fn shape(&self) -> &SharedShape {
        &self.shape
    }
}
