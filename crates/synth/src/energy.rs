//! The grasp energy of DexGraspNet (Wang et al., ICRA 2023, eq. 1-6), itself built on Differentiable
//! Force Closure (Liu et al., RA-L 2021):
//!
//! `E = E_fc + w_dis E_dis + w_pen E_pen + w_spen E_spen + w_joints E_joints`
//!
//! * Force closure, `E_fc = ‖G c‖₂` with contact points `x_i` (chosen among the hand's contact
//!   candidates), object normals `n_i = ∇d(x_i)/|∇d(x_i)|`, `c = [n_1; …; n_k]` and
//!   `G = [I … I; [x_1]_× … [x_k]_×]`, i.e. `G c = [Σ n_i; Σ x_i × n_i]`: the contact normals' net
//!   wrench (DFC's relaxation of force closure for unit normal forces).
//! * Contact distance, `E_dis = Σ_i |d(x_i)|`, the contacts on the object surface.
//! * Penetration, `E_pen = Σ_j max(-d(h_j), 0) + Σ_o depth_hand(o)`: hand surface points `h_j` inside
//!   the object SDF `d`, plus object surface points `o` inside the hand's collision primitives
//!   (DexGraspNet's term is the latter; the former keeps fingers from sinking in where primitives are small).
//! * Self-penetration, `E_spen = Σ_{i,j on different fingers} max(δ - ‖p_i - p_j‖, 0)` over keypoints.
//! * Joint limits, `E_joints = Σ_q max(q - q_hi, 0) + max(q_lo - q, 0)`.
//! * Wrap (this project's, off unless weighted): `E_wrap = Σ_L min(max(min_{p ∈ pads(L)} d(p), 0), r)`
//!   over the links with pads, `r` = [`WRAP_REACH`]: every link whose pads come within `r` of the
//!   object is drawn onto its surface, so that the hand closes round it rather than on four points.
//!
//! The gradient with respect to the grasp `[t, r6, q]` collects `∂E/∂x` for every involved link point
//! (contacts through `n_i`'s Jacobian `∂n/∂x = (I - n nᵀ)∇²d/|∇d|` as well) and maps them with the
//! hand's vector-Jacobian product. An object point `o` inside a primitive of link `L` enters as the
//! link point `T_L⁻¹ o` with gradient `-∂depth/∂o`: moving the link by `δ` moves `o` relative to it by `-δ`.

use geom::vec3::{add, cross, norm, scale, sub, Vec3};
use hand::LinkPoint;
use serde::{Deserialize, Serialize};

use crate::error::{Result, SynthError};
use crate::field::TrilinearField;
use crate::object_points::ObjectPoints;
use crate::synth_hand::{SynthHand, KEYPOINT_CLEARANCE};

/// Term weights (DexGraspNet's defaults: 100, 100, 10, 1 for dis, pen, spen, joints).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnergyWeights {
    pub fc: f64,
    pub dis: f64,
    pub pen: f64,
    pub spen: f64,
    pub joints: f64,
    /// Weight of `E_wrap`; 0 (the default) leaves the term out, and out of the configuration's
    /// JSON, so the fingerprints of runs made without it are unchanged.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub wrap: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// How far (m) a link's nearest pad may be from the surface for `E_wrap` to pull it in.
pub const WRAP_REACH: f64 = 0.02;

impl Default for EnergyWeights {
    fn default() -> Self {
        EnergyWeights {
            fc: 1.0,
            dis: 100.0,
            pen: 100.0,
            spen: 10.0,
            joints: 1.0,
            wrap: 0.0,
        }
    }
}

/// The terms of one grasp's energy (unweighted) and their weighted sum.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EnergyTerms {
    pub fc: f64,
    pub dis: f64,
    pub pen: f64,
    pub spen: f64,
    pub joints: f64,
    /// `E_wrap` (0 when the term is off, and then not written).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub wrap: f64,
    pub total: f64,
    /// Deepest hand surface point inside the object (m, 0 when none).
    pub max_penetration: f64,
    /// Largest `|d|` over the contacts (m).
    pub max_contact_distance: f64,
}

/// The energy of grasps of one hand on one object.
#[derive(Debug, Clone, Copy)]
pub struct GraspEnergy<'a> {
    pub hand: &'a SynthHand,
    pub field: &'a TrilinearField,
    /// Object surface points for the hand-primitive penetration term.
    pub object_points: &'a ObjectPoints,
    pub weights: EnergyWeights,
}

impl<'a> GraspEnergy<'a> {
    /// The energy terms of `grasp` with contacts at candidates `contacts`.
    pub fn energy(&self, grasp: &[f64], contacts: &[usize]) -> Result<EnergyTerms> {
        Ok(self.evaluate(grasp, contacts, false)?.0)
    }

    /// The energy terms and `∂E/∂grasp`.
    pub fn energy_and_gradient(
        &self,
        grasp: &[f64],
        contacts: &[usize],
    ) -> Result<(EnergyTerms, Vec<f64>)> {
        self.evaluate(grasp, contacts, true)
    }

    fn evaluate(
        &self,
        g: &[f64],
        contacts: &[usize],
        want_grad: bool,
    ) -> Result<(EnergyTerms, Vec<f64>)> {
        if let Some(i) = g.iter().position(|v| !v.is_finite()) {
            return Err(SynthError::NonFinite {
                what: "grasp".into(),
                location: format!("index {i}"),
            });
        }
        if let Some(&c) = contacts.iter().find(|&&c| c >= self.hand.candidates.len()) {
            return Err(SynthError::InvalidArgument(format!(
                "contact candidate {c} of {}",
                self.hand.candidates.len()
            )));
        }
        let model = &self.hand.model;
        let poses = model.link_poses(g)?;
        let w = self.weights;
        let mut t = EnergyTerms::default();
        let mut pts: Vec<LinkPoint> = Vec::new();
        let mut grads: Vec<Vec3> = Vec::new();

        let mut xs = Vec::with_capacity(contacts.len());
        let mut wrench = [0.0; 6];
        let mut normals = Vec::with_capacity(contacts.len());
        for &c in contacts {
            let lp = self.hand.candidates[c];
            let x = poses[lp.link].apply(lp.local);
            let s = self.field.sample(x);
            let (n, jn) = s.normal_with_jacobian();
            t.dis += s.distance.abs();
            t.max_contact_distance = t.max_contact_distance.max(s.distance.abs());
            let tq = cross(x, n);
            for a in 0..3 {
                wrench[a] += n[a];
                wrench[3 + a] += tq[a];
            }
            xs.push((lp, x, s.gradient, s.distance));
            normals.push((n, jn));
        }
        t.fc = wrench.iter().map(|v| v * v).sum::<f64>().sqrt();
        if want_grad {
            let u = if t.fc > 1e-12 {
                wrench.map(|v| v / t.fc)
            } else {
                [0.0; 6]
            };
            let (uf, ut) = ([u[0], u[1], u[2]], [u[3], u[4], u[5]]);
            for ((lp, x, grad_d, d), (n, jn)) in xs.iter().zip(&normals) {
                let gn = add(uf, cross(ut, *x));
                let through_n = [0, 1, 2].map(|b| (0..3).map(|a| jn[a][b] * gn[a]).sum::<f64>());
                let fc = add(cross(*n, ut), through_n);
                let dis = scale(*grad_d, d.signum());
                pts.push(*lp);
                grads.push(add(scale(fc, w.fc), scale(dis, w.dis)));
            }
        }

        if w.wrap != 0.0 {
            for pads in &self.hand.link_pads {
                let nearest = pads
                    .iter()
                    .map(|&c| {
                        let lp = self.hand.candidates[c];
                        let s = self.field.sample(poses[lp.link].apply(lp.local));
                        (lp, s)
                    })
                    .min_by(|a, b| a.1.distance.total_cmp(&b.1.distance));
                let Some((lp, s)) = nearest else { continue };
                t.wrap += s.distance.clamp(0.0, WRAP_REACH);
                if want_grad && s.distance > 0.0 && s.distance < WRAP_REACH {
                    pts.push(lp);
                    grads.push(scale(s.gradient, w.wrap));
                }
            }
        }

        for lp in &self.hand.penetration_points {
            let x = poses[lp.link].apply(lp.local);
            if !self.field.may_be_inside(x) {
                continue;
            }
            let s = self.field.sample(x);
            if s.distance < 0.0 {
                t.pen -= s.distance;
                t.max_penetration = t.max_penetration.max(-s.distance);
                if want_grad {
                    pts.push(*lp);
                    grads.push(scale(s.gradient, -w.pen));
                }
            }
        }

        let samples = self.object_points.points();
        let mut near = Vec::new();
        for prim in &self.hand.primitives {
            let frame = poses[prim.link].compose(&prim.origin);
            let inv = frame.inverse();
            let bound = prim.primitive.bound();
            self.object_points.near(frame.translation, bound, &mut near);
            for o in near.iter().map(|&i| samples[i as usize]) {
                if norm(sub(o, frame.translation)) >= bound {
                    continue;
                }
                let p = inv.apply(o);
                if let Some((depth, grad_local)) = prim.primitive.depth(p) {
                    t.pen += depth;
                    if want_grad {
                        pts.push(LinkPoint {
                            link: prim.link,
                            local: prim.origin.apply(p),
                        });
                        grads.push(scale(frame.rotate(grad_local), -w.pen));
                    }
                }
            }
        }

        let kp = &self.hand.keypoints;
        let kx: Vec<Vec3> = kp.iter().map(|p| poses[p.link].apply(p.local)).collect();
        for i in 0..kp.len() {
            for j in i + 1..kp.len() {
                if self.hand.keypoint_finger[i] == self.hand.keypoint_finger[j] {
                    continue;
                }
                let d = sub(kx[i], kx[j]);
                let r = norm(d);
                if r < KEYPOINT_CLEARANCE && r > 0.0 {
                    t.spen += KEYPOINT_CLEARANCE - r;
                    if want_grad {
                        let u = scale(d, w.spen / r);
                        pts.push(kp[i]);
                        grads.push(scale(u, -1.0));
                        pts.push(kp[j]);
                        grads.push(u);
                    }
                }
            }
        }

        let limits = model.limits();
        let mut joint_grad = vec![0.0; model.dof()];
        for (k, &q) in g[9..].iter().enumerate() {
            if q > limits.upper[k] {
                t.joints += q - limits.upper[k];
                joint_grad[k] = w.joints;
            } else if q < limits.lower[k] {
                t.joints += limits.lower[k] - q;
                joint_grad[k] = -w.joints;
            }
        }
        t.total = w.fc * t.fc
            + w.dis * t.dis
            + w.pen * t.pen
            + w.spen * t.spen
            + w.joints * t.joints
            + w.wrap * t.wrap;
        if !want_grad {
            return Ok((t, Vec::new()));
        }
        let mut grad = if pts.is_empty() {
            vec![0.0; model.grasp_dim()]
        } else {
            model.points_vjp(g, &pts, &grads)?
        };
        for (k, v) in joint_grad.into_iter().enumerate() {
            grad[9 + k] += v;
        }
        if let Some(i) = grad.iter().position(|v| !v.is_finite()) {
            return Err(SynthError::NonFinite {
                what: "energy gradient".into(),
                location: format!("index {i}"),
            });
        }
        Ok((t, grad))
    }
}
