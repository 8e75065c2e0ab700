//! Forward kinematics with derivatives with respect to the grasp `g = [t, r6, q]`, by a hand-written
//! Jacobian. A link-frame point `p` on link `L` maps to `x = R(r6) y + t` with `y = T_L(q) p`, so
//!
//! * `∂x/∂t = I`,
//! * `∂x/∂r6_k = (∂R/∂r6_k) y` (see [`rot6d_with_jacobian`]),
//! * `∂x/∂q_j = R (a_j × (y - o_j))` for a revolute joint `j` between the root and `L`
//!   (`a_j` its axis, `o_j` its origin, both in the root frame), `R a_j` for a prismatic one, 0 otherwise.
//!
//! The vector-Jacobian product `∂ℓ/∂g = Σ_i (∂x_i/∂g)ᵀ ∂ℓ/∂x_i` is computed without forming the
//! Jacobian: with `g'_i = Rᵀ ∂ℓ/∂x_i`, per-subtree sums `S = Σ y_i × g'_i`, `G = Σ g'_i` give
//! `∂ℓ/∂q_j = a_j · (S_j - o_j × G_j)`, and `∂ℓ/∂r6_k = Σ_ab (∂R/∂r6_k)_ab M_ab` with `M = Σ_i ∂ℓ/∂x_i y_iᵀ`.

use geom::vec3::{add, cross, dot, sub, Vec3};
use rayon::prelude::*;

use crate::error::{HandError, Result};
use crate::hand_model::{HandModel, LinkPoint};
use crate::pose::{mat_t_vec, mat_vec, Mat3, Pose};
use crate::real::Real;
use crate::rotation::rot6d_with_jacobian;
use crate::urdf::JointKind;

/// Object-frame positions of link points and their Jacobian with respect to the grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct PointsJacobian {
    pub positions: Vec<Vec3>,
    /// Row-major `[P, 3, D]` with `D = 9 + n`: `jacobian[(i * 3 + a) * D + k] = ∂x_{i,a} / ∂g_k`.
    pub jacobian: Vec<f64>,
    /// `D`.
    pub grasp_dim: usize,
}

struct Frames {
    rotation: Mat3,
    d_rotation: [Mat3; 6],
    translation: Vec3,
    /// Link poses in the root frame.
    links: Vec<Pose>,
    /// Per coordinate: joint axis and origin in the root frame, and whether it is prismatic.
    axes: Vec<(Vec3, Vec3, bool)>,
}

impl HandModel {
    fn frames(&self, g: &[f64]) -> Frames {
        let r6 = [g[3], g[4], g[5], g[6], g[7], g[8]];
        let (rotation, d_rotation) = rot6d_with_jacobian(&r6, self.decoding());
        let links = self.tree().link_poses(&g[9..]);
        let axes = (0..self.dof())
            .map(|d| {
                let joint = self.tree().dof_joint(d);
                let child = &links[joint.child];
                (
                    child.rotate(joint.axis),
                    child.translation,
                    joint.kind == JointKind::Prismatic,
                )
            })
            .collect();
        Frames {
            rotation,
            d_rotation,
            translation: [g[0], g[1], g[2]],
            links,
            axes,
        }
    }

    /// Positions of `points` for one grasp and the full Jacobian `∂x/∂g`.
    pub fn points_with_jacobian(
        &self,
        grasp: &[f64],
        points: &[LinkPoint],
    ) -> Result<PointsJacobian> {
        self.check_grasp(grasp)?;
        self.check_points(points)?;
        let f = self.frames(grasp);
        let d = self.grasp_dim();
        let mut positions = Vec::with_capacity(points.len());
        let mut jac = vec![0.0; points.len() * 3 * d];
        for (i, lp) in points.iter().enumerate() {
            let y = f.links[lp.link].apply(lp.local);
            positions.push(add(mat_vec(&f.rotation, y), f.translation));
            let block = &mut jac[i * 3 * d..(i + 1) * 3 * d];
            for a in 0..3 {
                block[a * d + a] = 1.0;
            }
            for (k, dr) in f.d_rotation.iter().enumerate() {
                let col = mat_vec(dr, y);
                for a in 0..3 {
                    block[a * d + 3 + k] = col[a];
                }
            }
            for &q in self.link_dofs(lp.link) {
                let (axis, origin, prismatic) = f.axes[q];
                let local = if prismatic {
                    axis
                } else {
                    cross(axis, sub(y, origin))
                };
                let col = mat_vec(&f.rotation, local);
                for a in 0..3 {
                    block[a * d + 9 + q] = col[a];
                }
            }
        }
        Ok(PointsJacobian {
            positions,
            jacobian: jac,
            grasp_dim: d,
        })
    }

    /// The vector-Jacobian product `∂ℓ/∂g` for one grasp, given `∂ℓ/∂x_i` for each point.
    pub fn points_vjp(
        &self,
        grasp: &[f64],
        points: &[LinkPoint],
        grad: &[Vec3],
    ) -> Result<Vec<f64>> {
        self.check_grasp(grasp)?;
        self.check_points(points)?;
        if grad.len() != points.len() {
            return Err(HandError::shape(
                "points_vjp gradient",
                format!("{} vectors (one per point)", points.len()),
                format!("{}", grad.len()),
            ));
        }
        Ok(self.vjp_unchecked(grasp, points, grad.iter().copied()))
    }

    fn vjp_unchecked(
        &self,
        g: &[f64],
        points: &[LinkPoint],
        grad: impl Iterator<Item = Vec3>,
    ) -> Vec<f64> {
        let f = self.frames(g);
        let n_links = self.tree().links().len();
        let mut s = vec![[0.0; 3]; n_links];
        let mut gsum = vec![[0.0; 3]; n_links];
        let mut total = [0.0; 3];
        let mut m = [[0.0; 3]; 3];
        for (lp, gi) in points.iter().zip(grad) {
            let y = f.links[lp.link].apply(lp.local);
            total = add(total, gi);
            for (a, row) in m.iter_mut().enumerate() {
                for (c, v) in row.iter_mut().enumerate() {
                    *v += gi[a] * y[c];
                }
            }
            let gl = mat_t_vec(&f.rotation, gi);
            s[lp.link] = add(s[lp.link], cross(y, gl));
            gsum[lp.link] = add(gsum[lp.link], gl);
        }
        // subtree sums: children come after their parents in depth-first order
        for joint in self.tree().joints().iter().rev() {
            s[joint.parent] = add(s[joint.parent], s[joint.child]);
            gsum[joint.parent] = add(gsum[joint.parent], gsum[joint.child]);
        }
        let mut out = vec![0.0; self.grasp_dim()];
        out[..3].copy_from_slice(&total);
        for (k, dr) in f.d_rotation.iter().enumerate() {
            out[3 + k] = (0..3).map(|a| dot(dr[a], m[a])).sum();
        }
        for q in 0..self.dof() {
            let child = self.tree().dof_joint(q).child;
            let (axis, origin, prismatic) = f.axes[q];
            out[9 + q] = if prismatic {
                dot(axis, gsum[child])
            } else {
                dot(axis, sub(s[child], cross(origin, gsum[child])))
            };
        }
        out
    }

    /// Batched vector-Jacobian product over the hand's surface points: `grasps` is `[B, D]`, `grad`
    /// is `[B, P]` (`P` = surface points), the result `[B, D]`. Parallel over grasps.
    pub fn surface_vjp_batch<T: Real>(&self, grasps: &[T], grad: &[[T; 3]]) -> Result<Vec<T>> {
        self.points_vjp_batch(grasps, &self.surface().points, grad)
    }

    /// Batched vector-Jacobian product for arbitrary link points (e.g. contact candidates).
    pub fn points_vjp_batch<T: Real>(
        &self,
        grasps: &[T],
        points: &[LinkPoint],
        grad: &[[T; 3]],
    ) -> Result<Vec<T>> {
        let b = self.check_batch(grasps.len())?;
        self.check_points(points)?;
        let p = points.len();
        if grad.len() != b * p {
            return Err(HandError::shape(
                "points_vjp_batch gradient",
                format!("[{b}, {p}] vectors"),
                format!("{} vectors", grad.len()),
            ));
        }
        let d = self.grasp_dim();
        let rows: Vec<Result<Vec<f64>>> = (0..b)
            .into_par_iter()
            .map(|i| {
                let g: Vec<f64> = grasps[i * d..(i + 1) * d]
                    .iter()
                    .map(|v| v.to_f64())
                    .collect();
                self.check_grasp(&g)?;
                let gi = grad[i * p..(i + 1) * p].iter().map(|v| v.map(Real::to_f64));
                Ok(self.vjp_unchecked(&g, points, gi))
            })
            .collect();
        let mut out = Vec::with_capacity(b * d);
        for r in rows {
            out.extend(r?.into_iter().map(T::from_f64));
        }
        Ok(out)
    }

    /// Object-frame positions of arbitrary link points for a batch `[B, D]`, row-major `[B, P]`.
    pub fn points_batch<T: Real>(&self, grasps: &[T], points: &[LinkPoint]) -> Result<Vec<[T; 3]>> {
        let b = self.check_batch(grasps.len())?;
        self.check_points(points)?;
        let d = self.grasp_dim();
        let rows: Vec<Result<Vec<[T; 3]>>> = (0..b)
            .into_par_iter()
            .map(|i| {
                let g: Vec<f64> = grasps[i * d..(i + 1) * d]
                    .iter()
                    .map(|v| v.to_f64())
                    .collect();
                let poses = self.link_poses(&g)?;
                Ok(points
                    .iter()
                    .map(|lp| poses[lp.link].apply(lp.local).map(T::from_f64))
                    .collect())
            })
            .collect();
        let mut out = Vec::with_capacity(b * points.len());
        for r in rows {
            out.extend(r?);
        }
        Ok(out)
    }

    fn check_points(&self, points: &[LinkPoint]) -> Result<()> {
        let n = self.tree().links().len();
        match points.iter().position(|p| p.link >= n) {
            Some(i) => Err(HandError::shape(
                "link points",
                format!("link indices below {n}"),
                format!("point {i} on link {}", points[i].link),
            )),
            None => Ok(()),
        }
    }
}
