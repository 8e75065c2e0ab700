//! Hand surface points against the object: signed distances of the 64-per-link visual surface samples,
//! from which come the squeeze mask, the penetration depth and the contact count.
//!
//! Every consumer asks only whether a point is inside the object (penetration) or within a few
//! millimetres of it (squeeze mask, contact count), so a point farther than the measurement's cutoff
//! from the mesh's bounding box (hence from the mesh) is not measured: its distance is `+inf`. The
//! others get the exact signed distance (BVH closest point, winding-number sign).

use geom::vec3::Vec3;
use hand::HandModel;

use crate::error::Result;
use crate::frame::SceneGrasp;
use crate::object::ObjectModel;

/// Distance (m) under which a link counts as in contact (docs/protocol.md, "Other metrics").
pub const CONTACT_DISTANCE: f64 = 0.005;

/// The hand's surface samples at one grasp, in the object's scene frame.
#[derive(Debug, Clone)]
pub struct SurfaceContact {
    /// Hand link of each point.
    pub links: Vec<usize>,
    pub points: Vec<Vec3>,
    /// Unit outward normals of the hand surface.
    pub normals: Vec<Vec3>,
    /// Signed distance to the object surface (negative inside the object); `+inf` for points farther
    /// than the cutoff from the mesh's bounding box.
    pub distances: Vec<f64>,
}

impl SurfaceContact {
    /// Places the hand's surface samples at `grasp` and measures those within `cutoff` (m) of the object
    /// mesh's bounding box against the mesh (see the module docs).
    pub fn measure(
        hand: &HandModel,
        object: &ObjectModel,
        grasp: &SceneGrasp,
        cutoff: f64,
    ) -> Result<Self> {
        let poses = hand.link_poses(grasp.as_slice())?;
        let surface = hand.surface();
        let mut out = SurfaceContact {
            links: Vec::with_capacity(surface.points.len()),
            points: Vec::with_capacity(surface.points.len()),
            normals: Vec::with_capacity(surface.points.len()),
            distances: Vec::with_capacity(surface.points.len()),
        };
        for (lp, n) in surface.points.iter().zip(&surface.normals) {
            let pose = &poses[lp.link];
            let p = pose.apply(lp.local);
            out.links.push(lp.link);
            out.points.push(p);
            out.normals.push(pose.rotate(*n));
            out.distances
                .push(if object.bounds().distance_squared(p) > cutoff * cutoff {
                    f64::INFINITY
                } else {
                    object.query().signed_distance(p).distance
                });
        }
        Ok(out)
    }

    /// The largest depth of a surface point inside the object (mm), 0 when none is inside.
    pub fn penetration_mm(&self) -> f64 {
        self.distances.iter().fold(0.0f64, |m, &d| m.max(-d)) * 1000.0
    }

    /// The number of links with a surface point closer than `distance` to the object (or inside it).
    pub fn links_within(&self, distance: f64) -> usize {
        let mut links: Vec<usize> = self
            .links
            .iter()
            .zip(&self.distances)
            .filter(|(_, &d)| d < distance)
            .map(|(&l, _)| l)
            .collect();
        links.sort_unstable();
        links.dedup();
        links.len()
    }
}
