//! `L_phys = L_stability + a1 L_range + a2 L_limit + a3 L_pen` (GAGrasp §4.3, `a1 = 0.01`, `a2 = 10`;
//! `a3 L_pen` is this project's penetration term, [`crate::PenetrationLoss`]) and its gradient with
//! respect to the grasp `g = [t, r6, q]`, batched and threaded over grasps.
//!
//! Two configurations: [`PhysConfig::default`] is the paper's loss (`a3 = 0`, used for guidance);
//! [`PhysConfig::refinement`] adds `a3 = 0.1` (`gagrasp refine` uses it: without it, descent pushes the
//! fingers into the object).
//!
//! Contacts come from the hand's surface points `p_i = R(r6) T_link(q) p_i^link + t` tested against the
//! object field: `d_i = d(p_i)`, `n_i = ∇d/|∇d|`. The chain rule back to the points is
//! `∂L/∂p_i = −φ̄_i ∇d + (∂n/∂p)ᵀ n̄_i + r̄_i + a3 ∂L_pen/∂d_i ∇d` with `∂n/∂p = (I − n nᵀ) ∇²d / |∇d|`,
//! then the hand's hand-written FK vector-Jacobian product gives `∂L/∂g`. Every point with `d < 0` is a
//! candidate (the candidate cutoff `δ + margin` is positive), so `L_pen` sees every penetrating point.

use geom::vec3::{add, dot, norm, scale, sub, Vec3};
use hand::{Grasp, HandModel, LinkPoint};
use rayon::prelude::*;

use crate::error::{DiffPhysError, Result};
use crate::field::ObjectField;
use crate::limits::{JointLimitLoss, RangeLoss};
use crate::penetration::PenetrationLoss;
use crate::stability::{ContactPoint, StabilityLoss};

/// Everything that defines `L_phys`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysConfig {
    pub stability: StabilityLoss,
    /// Contact padding `δ` (m): a point counts as penetrating when `d(p) < δ`.
    pub padding: f64,
    /// Points with `d(p) > δ + candidate_margin` are not simulated (and get no leaky gradient).
    pub candidate_margin: f64,
    /// `a1`.
    pub range_weight: f64,
    /// `a2`.
    pub limit_weight: f64,
    /// `D_min` of [`RangeLoss`] (m).
    pub range_min_distance: f64,
    /// `D_max − ρ` of [`RangeLoss`] (m).
    pub range_reach: f64,
    /// `a3`, the weight of [`PenetrationLoss`] (0 in the paper's loss).
    pub penetration_weight: f64,
}

impl Default for PhysConfig {
    fn default() -> Self {
        PhysConfig {
            stability: StabilityLoss::default(),
            padding: 2.0e-3,
            candidate_margin: 0.005,
            range_weight: 0.01,
            limit_weight: 10.0,
            range_min_distance: 0.15,
            range_reach: 0.42,
            penetration_weight: 0.0,
        }
    }
}

impl PhysConfig {
    /// `a3` of [`PhysConfig::refinement`], chosen by measurement (`refine_figures` example, 100 steps,
    /// `sim` evaluator success isaac / strict and mean penetration, first 64 GenDexGrasp apple grasps
    /// from 63 / 58, 18.05 mm; perturbed copies from 62 / 52, 20.58 mm):
    ///
    /// | a3 | apple | perturbed |
    /// |---|---|---|
    /// | 0 (paper) | 64 / 57, 19.58 mm | 62 / 58, 22.24 mm |
    /// | 0.01 | 63 / 55, 16.77 mm | 63 / 56, 19.01 mm |
    /// | 0.03 | 62 / 58, 15.41 mm | 61 / 55, 15.76 mm |
    /// | 0.1 | 61 / 60, 13.06 mm | 63 / 57, 13.63 mm |
    /// | 0.3 | 61 / 57, 9.01 mm | 59 / 52, 9.42 mm |
    /// | 1 | 61 / 52, 5.70 mm | 56 / 47, 4.41 mm |
    /// | 10 | 42 / 18, 1.33 mm | 39 / 18, 1.36 mm |
    ///
    /// The evaluator holds deeply penetrating grasps by resolving the overlap, so every reduction in
    /// depth costs some success; 0.1 is the largest weight that keeps it within noise. On the first
    /// 256 grasps: apple 252 / 234, 17.03 mm -> 248 / 235, 11.22 mm (paper: 253 / 237, 17.82 mm);
    /// perturbed 248 / 221, 20.13 mm -> 249 / 229, 12.09 mm (paper: 249 / 236, 20.37 mm).
    pub const REFINEMENT_PENETRATION_WEIGHT: f64 = 0.1;

    /// The paper's loss plus `a3 L_pen` with `a3` = [`PhysConfig::REFINEMENT_PENETRATION_WEIGHT`]: what
    /// `gagrasp refine` descends.
    pub fn refinement() -> Self {
        PhysConfig {
            penetration_weight: Self::REFINEMENT_PENETRATION_WEIGHT,
            ..PhysConfig::default()
        }
    }

    pub fn validate(&self) -> Result<()> {
        self.stability.validate()?;
        let checks: [(&'static str, f64); 5] = [
            ("padding", self.padding),
            ("candidate_margin", self.candidate_margin),
            ("range_weight", self.range_weight),
            ("limit_weight", self.limit_weight),
            ("penetration_weight", self.penetration_weight),
        ];
        for (field, v) in checks {
            if !(v.is_finite() && v >= 0.0) {
                return Err(DiffPhysError::config(
                    field,
                    format!("{v} must be finite and >= 0"),
                ));
            }
        }
        if self.padding > 0.1 {
            return Err(DiffPhysError::config(
                "padding",
                format!("{} m is more than 0.1 m", self.padding),
            ));
        }
        Ok(())
    }
}

/// `L_phys` of one grasp, its parts, and `∂L_phys/∂g`.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysEval {
    /// `L_phys`.
    pub loss: f64,
    pub stability: f64,
    pub range: f64,
    pub limit: f64,
    /// `L_pen` (computed whatever its weight).
    pub penetration: f64,
    /// Deepest hand surface point inside the object field (m, 0 when none is inside).
    pub max_depth: f64,
    /// `∂L_phys/∂g` in the grasp layout `[t 3, r6 6, q n]` (leaky part included when enabled).
    pub grad: Vec<f64>,
    /// Hand points in contact (`d < δ`) at the initial pose.
    pub contacts: usize,
    /// Contact candidates simulated.
    pub candidates: usize,
}

/// The candidates of one grasp, with what the chain rule back to the points needs.
struct Candidates {
    points: Vec<ContactPoint>,
    link_points: Vec<LinkPoint>,
    /// `d(p)`, for `L_pen`.
    distance: Vec<f64>,
    /// `∇d` and `(I − n nᵀ) / |∇d|` applied later with the Hessian.
    gradient: Vec<Vec3>,
    hessian: Vec<[Vec3; 3]>,
    contacts: usize,
}

/// The batched `L_phys` evaluator for one object and one hand. `Sync`: evaluate from any thread.
#[derive(Debug, Clone)]
pub struct PhysLoss<'a> {
    object: &'a ObjectField,
    hand: &'a HandModel,
    config: PhysConfig,
    limit: JointLimitLoss,
    range: RangeLoss,
    penetration: PenetrationLoss,
}

impl<'a> PhysLoss<'a> {
    pub fn new(object: &'a ObjectField, hand: &'a HandModel, config: PhysConfig) -> Result<Self> {
        config.validate()?;
        if hand.surface().points.is_empty() {
            return Err(DiffPhysError::config(
                "hand",
                format!("hand model {:?} has no surface points", hand.name()),
            ));
        }
        let range = RangeLoss::new(hand.limits(), config.range_min_distance, config.range_reach)?;
        Ok(PhysLoss {
            object,
            hand,
            config,
            limit: JointLimitLoss::new(hand.limits().clone()),
            range,
            penetration: PenetrationLoss::new(hand.surface().points.len()),
        })
    }

    pub fn config(&self) -> &PhysConfig {
        &self.config
    }

    pub fn hand(&self) -> &HandModel {
        self.hand
    }

    pub fn object(&self) -> &ObjectField {
        self.object
    }

    /// Sets the contact padding `δ` (for a padding schedule across refinement or denoising steps).
    pub fn set_padding(&mut self, padding: f64) -> Result<()> {
        let mut c = self.config;
        c.padding = padding;
        c.validate()?;
        self.config = c;
        Ok(())
    }

    /// `L_phys` and `∂L_phys/∂g` of every grasp, in parallel over grasps; one result per grasp (a grasp
    /// of the wrong length or with a NaN/inf value gets its own error). Each grasp is evaluated
    /// sequentially, so the results do not depend on the number of threads.
    pub fn loss_and_grad(&self, grasps: &[Grasp]) -> Vec<Result<PhysEval>> {
        grasps
            .par_iter()
            .enumerate()
            .map(|(i, g)| self.evaluate_one(i, &g.to_vec(), true))
            .collect()
    }

    /// Like [`PhysLoss::loss_and_grad`] on a flat row-major batch `[B, 9 + n]` (f32 or f64 callers
    /// widen to f64 first).
    pub fn loss_and_grad_flat(&self, grasps: &[f64]) -> Result<Vec<Result<PhysEval>>> {
        let d = self.hand.grasp_dim();
        if !grasps.chunks_exact(d).remainder().is_empty() {
            return Err(DiffPhysError::config(
                "grasp batch",
                format!(
                    "{} floats is not a multiple of the grasp length {d}",
                    grasps.len()
                ),
            ));
        }
        Ok(grasps
            .par_chunks(d)
            .enumerate()
            .map(|(i, g)| self.evaluate_one(i, g, true))
            .collect())
    }

    /// `L_phys` alone (no gradient).
    pub fn loss(&self, grasps: &[Grasp]) -> Vec<Result<PhysEval>> {
        grasps
            .par_iter()
            .enumerate()
            .map(|(i, g)| self.evaluate_one(i, &g.to_vec(), false))
            .collect()
    }

    /// Evaluates one flat grasp; `index` names it in errors.
    pub fn evaluate_one(&self, index: usize, g: &[f64], grad: bool) -> Result<PhysEval> {
        let d = self.hand.grasp_dim();
        if g.len() != d {
            return Err(DiffPhysError::grasp(
                index,
                format!(
                    "has {} values, expected {d} ([t 3, r6 6, q {}])",
                    g.len(),
                    d - 9
                ),
            ));
        }
        if let Some(k) = g.iter().position(|v| !v.is_finite()) {
            return Err(DiffPhysError::grasp(
                index,
                format!("value {k} is {} (NaN or infinite)", g[k]),
            ));
        }
        let a = g[3..6].iter().map(|v| v * v).sum::<f64>();
        let b = g[6..9].iter().map(|v| v * v).sum::<f64>();
        if a < 1e-12 || b < 1e-12 {
            return Err(DiffPhysError::grasp(
                index,
                "a 6D rotation column is zero".to_string(),
            ));
        }
        let cand = self.candidates(g)?;
        let radius = self.object.radius();
        let st = self.config.stability.evaluate(&cand.points, radius, grad);
        let mut grad_g = vec![0.0; d];
        let (mut gt, mut gq) = (vec![0.0; 3], vec![0.0; d - 9]);
        let range = self.range.evaluate(
            [g[0], g[1], g[2]],
            &g[9..],
            self.object.centre(),
            radius,
            &mut gt,
            &mut gq,
        );
        let mut gl = vec![0.0; d - 9];
        let limit = self.limit.evaluate(&g[9..], &mut gl);
        let wp = self.config.penetration_weight;
        let mut penetration = 0.0;
        let mut max_depth = 0.0f64;
        let depth_grads: Vec<f64> = cand
            .distance
            .iter()
            .map(|&dist| {
                let (v, dv) = self.penetration.term(dist);
                penetration += v;
                max_depth = max_depth.max(-dist);
                wp * dv
            })
            .collect();
        if grad {
            let point_grads: Vec<Vec3> = cand
                .points
                .iter()
                .zip(&st.grads)
                .zip(cand.gradient.iter().zip(&cand.hessian))
                .zip(&depth_grads)
                .map(|(((p, pg), (gd, h)), dpen)| {
                    // φ = δ − d, so ∂L/∂d = a3 ∂L_pen/∂d − φ̄
                    let phi_bar = pg.penetration + pg.penetration_leak - dpen;
                    // ∂n/∂p ᵀ n̄ = H (I − n nᵀ) n̄ / |∇d|
                    let proj = sub(pg.normal, scale(p.normal, dot(p.normal, pg.normal)));
                    let hp = [dot(h[0], proj), dot(h[1], proj), dot(h[2], proj)];
                    let dn = scale(hp, 1.0 / norm(*gd));
                    add(add(scale(*gd, -phi_bar), dn), pg.lever)
                })
                .collect();
            if !cand.link_points.is_empty() {
                grad_g = self.hand.points_vjp(g, &cand.link_points, &point_grads)?;
            }
            let (wr, wl) = (self.config.range_weight, self.config.limit_weight);
            for a in 0..3 {
                grad_g[a] += wr * gt[a];
            }
            for j in 0..d - 9 {
                grad_g[9 + j] += wr * gq[j] + wl * gl[j];
            }
        }
        Ok(PhysEval {
            loss: st.loss
                + self.config.range_weight * range
                + self.config.limit_weight * limit
                + wp * penetration,
            stability: st.loss,
            range,
            limit,
            penetration,
            max_depth,
            grad: if grad { grad_g } else { Vec::new() },
            contacts: cand.contacts,
            candidates: cand.points.len(),
        })
    }

    fn candidates(&self, g: &[f64]) -> Result<Candidates> {
        let surface = &self.hand.surface().points;
        let positions = self.hand.transform_points(g, surface)?;
        let delta = self.config.padding;
        let cutoff = delta + self.config.candidate_margin;
        let coarse_cutoff = cutoff + 2.0 * self.object.grid().spacing();
        let centre = self.object.centre();
        let mut out = Candidates {
            points: Vec::new(),
            link_points: Vec::new(),
            distance: Vec::new(),
            gradient: Vec::new(),
            hessian: Vec::new(),
            contacts: 0,
        };
        for (lp, &p) in surface.iter().zip(&positions) {
            if self.object.coarse_distance(p) > coarse_cutoff {
                continue;
            }
            let Some(s) = self.object.sample(p) else {
                continue;
            };
            let gn = norm(s.gradient);
            if s.distance > cutoff || gn < 1e-9 {
                continue;
            }
            if s.distance < delta {
                out.contacts += 1;
            }
            out.points.push(ContactPoint {
                penetration: delta - s.distance,
                normal: scale(s.gradient, 1.0 / gn),
                lever: sub(p, centre),
            });
            out.link_points.push(*lp);
            out.distance.push(s.distance);
            out.gradient.push(s.gradient);
            out.hessian.push(s.hessian);
        }
        Ok(out)
    }
}
