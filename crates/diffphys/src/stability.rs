//! `L_stability`: the object, released with each of `M` initial velocities, is simulated for `T_sim`
//! steps against the static hand's contact points, and the final velocities are penalised (GAGrasp §4.3;
//! Fast-Grasp'D's base loss `‖v‖² + (‖ω‖ ρ)²`, Turpin et al. 2023).
//!
//! # Model (object frame, unit mass, hand static)
//! Each candidate hand point `i` carries its penetration `φ_i = δ − d(p_i)` (`δ` the contact padding),
//! the object's outward normal `n_i = ∇d/|∇d|` at `p_i` and the lever `r_i = p_i − c` about the centre
//! of mass `c`. The object's state is its displacement `x`, rotation vector `θ`, velocity `v` and angular
//! velocity `ω`; the contact geometry is linearised about the initial pose (the displacement over
//! `T_sim dt` is millimetres): the material point under `p_i` has moved by `u_i = x + θ × r_i`, so
//! `φ_i(t) = φ_i + n_i · u_i`, and moves at `v_p = v + ω × r_i`. With the per-contact force `F_i` of
//! [`ContactModel`] and the contact normaliser `W = W₀ + Σ_i w(φ_i(t))`, the semi-implicit (symplectic)
//! Euler step is
//!
//! ```text
//! v' = v + dt F / W,         F = Σ_i F_i
//! ω' = ω + dt τ / (W I),     τ = Σ_i r_i × F_i,  I = 0.4 ρ²  (unit-mass sphere of radius ρ, as Fast-Grasp'D)
//! x' = x + dt v',   θ' = θ + dt ω'
//! ```
//!
//! Dividing by `W ≈` the number of touching points is the penalty analogue of Fast-Grasp'D's averaging of
//! contact corrections: the dynamics do not depend on how densely the hand surface is sampled, and the
//! total stiffness stays near `k`, so the explicit step is stable (`√(2.5 k) dt < 2`) for any number of
//! contacts.
//!
//! The loss is `L_stability = (1/M) Σ_j (|v_T|² + ρ² |ω_T|²)` over the `M` initial states
//! `(v_0, ω_0) = (s e, 0)` for `e ∈ {±x, ±y, ±z}`. With no contact, `v_T = v_0` and `L = s²`.
//!
//! # Adjoint
//! Reverse mode over the `T_sim` steps with the stored states: with `λ` the adjoints of the state after a
//! step, `F̄ = dt (λ_v + dt λ_x)` and `τ̄ = dt (λ_ω + dt λ_θ) / I` are the adjoints of the accelerations,
//! a contact's force gets `(F̄ + τ̄ × r_i) / W`, the normaliser `W̄ = −(F̄·F + τ̄·τ)/W²`, and the chain
//! through `φ_i(t)`, `v_p` and the levers gives the state adjoints of the previous step and the
//! per-point adjoints `∂L/∂φ_i`, `∂L/∂n_i`, `∂L/∂r_i` (see [`ContactModel::adjoint`]).
//! Points are visited in order of decreasing `φ_i`, and a step stops at the first point with
//! `φ_i ≤ −(|x| + |θ| max_i |r_i|)`, which bounds `−n_i · u_i`: no later point can touch.
//!
//! # Leaky gradient (Fast-Grasp'D, Turpin et al. 2023)
//! A point out of contact exerts no force, so its exact gradient is zero and a sparse contact set never
//! grows. Fast-Grasp'D's custom adjoint passes a fraction `r` of a negative upstream gradient on the
//! penetration of such points. Here the upstream gradient of a point `i` with `φ_i ≤ 0` is that of a
//! constant frictionless penalty force `k ψ` along `−n_i` held over the whole simulation of direction
//! `j`: `ψ̄_ij = −k (n_i · A_j + (r_i × n_i) · B_j)` with `A_j = Σ_t F̄_t / W_t`, `B_j = Σ_t τ̄_t / W_t`,
//! and the leak is `φ̄_i^leak = r Σ_j min(ψ̄_ij, 0)` (only directions where more contact would lower the
//! loss). It is returned separately from the exact gradient and never enters the adjoint state.

use geom::vec3::{add, cross, dot, norm, scale, Vec3};

use crate::contact::ContactModel;
use crate::error::{DiffPhysError, Result};

/// One contact candidate as the simulation sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPoint {
    /// `φ_i = δ − d(p_i)` (positive in contact).
    pub penetration: f64,
    /// Outward unit normal of the object at `p_i`.
    pub normal: Vec3,
    /// `r_i = p_i − c`.
    pub lever: Vec3,
}

/// `∂L/∂` each input of a [`ContactPoint`], plus the leaky part on the penetration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactPointGrad {
    pub penetration: f64,
    pub penetration_leak: f64,
    pub normal: Vec3,
    pub lever: Vec3,
}

/// The simulation settings of `L_stability`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityLoss {
    pub contact: ContactModel,
    /// Time step (s).
    pub dt: f64,
    /// `T_sim`.
    pub steps: usize,
    /// `s`: speed of the 6 initial velocities (m/s).
    pub speed: f64,
    /// `W₀`: floor of the contact normaliser.
    pub count_floor: f64,
}

impl Default for StabilityLoss {
    /// `dt` 2 ms, `T_sim` 12 (24 ms), `s` 1 m/s, `W₀` 4.
    fn default() -> Self {
        StabilityLoss {
            contact: ContactModel::default(),
            dt: 2.0e-3,
            steps: 12,
            speed: 1.0,
            count_floor: 4.0,
        }
    }
}

/// The object's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct State {
    x: Vec3,
    theta: Vec3,
    v: Vec3,
    w: Vec3,
}

/// Summed force, torque and weight of one step.
#[derive(Debug, Clone, Copy)]
struct StepLoad {
    force: Vec3,
    torque: Vec3,
    normaliser: f64,
}

/// The result of one evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityEval {
    pub loss: f64,
    /// Final `(v_T, ω_T)` per direction.
    pub final_velocities: Vec<(Vec3, Vec3)>,
    /// Per-point adjoints (empty unless requested).
    pub grads: Vec<ContactPointGrad>,
}

/// The `M = 6` initial velocities `s e`, `e ∈ {+x, −x, +y, −y, +z, −z}`.
pub fn initial_velocities(speed: f64) -> [Vec3; 6] {
    [
        [speed, 0.0, 0.0],
        [-speed, 0.0, 0.0],
        [0.0, speed, 0.0],
        [0.0, -speed, 0.0],
        [0.0, 0.0, speed],
        [0.0, 0.0, -speed],
    ]
}

impl StabilityLoss {
    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        self.contact.validate()?;
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(DiffPhysError::config(
                "stability.dt",
                format!("{} must be > 0", self.dt),
            ));
        }
        if self.steps == 0 || self.steps > 100_000 {
            return Err(DiffPhysError::config(
                "stability.steps",
                format!("{} must be in 1..=100000", self.steps),
            ));
        }
        if !(self.speed.is_finite() && self.speed >= 0.0) {
            return Err(DiffPhysError::config(
                "stability.speed",
                format!("{} must be finite and >= 0", self.speed),
            ));
        }
        if !(self.count_floor.is_finite() && self.count_floor > 0.0) {
            return Err(DiffPhysError::config(
                "stability.count_floor",
                format!("{} must be > 0", self.count_floor),
            ));
        }
        Ok(())
    }

    fn load(&self, points: &[ContactPoint], s: &State, lever_max: f64) -> StepLoad {
        let mut force = [0.0; 3];
        let mut torque = [0.0; 3];
        let mut weight = 0.0;
        let reach = -(norm(s.x) + norm(s.theta) * lever_max);
        for p in points {
            if p.penetration <= reach {
                break;
            }
            let u = add(s.x, cross(s.theta, p.lever));
            let phi = p.penetration + dot(p.normal, u);
            if phi <= 0.0 {
                continue;
            }
            let vp = add(s.v, cross(s.w, p.lever));
            let c = self.contact.force(phi, p.normal, vp);
            force = add(force, c.force);
            torque = add(torque, cross(p.lever, c.force));
            weight += c.weight;
        }
        StepLoad {
            force,
            torque,
            normaliser: self.count_floor + weight,
        }
    }

    /// Simulates every direction and returns `L_stability`; with `grad`, also the per-point adjoints.
    /// `radius` is the object's `ρ`.
    pub fn evaluate(&self, points: &[ContactPoint], radius: f64, grad: bool) -> StabilityEval {
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by(|&a, &b| points[b].penetration.total_cmp(&points[a].penetration));
        let sorted: Vec<ContactPoint> = order.iter().map(|&i| points[i]).collect();
        let mut e = self.evaluate_sorted(&sorted, radius, grad);
        if grad {
            let mut grads = vec![ContactPointGrad::default(); points.len()];
            for (g, &i) in e.grads.iter().zip(&order) {
                grads[i] = *g;
            }
            e.grads = grads;
        }
        e
    }

    fn evaluate_sorted(&self, points: &[ContactPoint], radius: f64, grad: bool) -> StabilityEval {
        let lever_max = points.iter().map(|p| norm(p.lever)).fold(0.0, f64::max);
        let inv_inertia = 1.0 / (0.4 * radius * radius);
        let dirs = initial_velocities(self.speed);
        let m = dirs.len() as f64;
        let mut loss = 0.0;
        let mut finals = Vec::with_capacity(dirs.len());
        let mut grads = if grad {
            vec![ContactPointGrad::default(); points.len()]
        } else {
            Vec::new()
        };
        let mut states = Vec::with_capacity(self.steps + 1);
        let mut loads = Vec::with_capacity(self.steps);
        for v0 in dirs {
            states.clear();
            loads.clear();
            let mut s = State {
                v: v0,
                ..State::default()
            };
            states.push(s);
            for _ in 0..self.steps {
                let l = self.load(points, &s, lever_max);
                let a = scale(l.force, self.dt / l.normaliser);
                let alpha = scale(l.torque, self.dt * inv_inertia / l.normaliser);
                s.v = add(s.v, a);
                s.w = add(s.w, alpha);
                s.x = add(s.x, scale(s.v, self.dt));
                s.theta = add(s.theta, scale(s.w, self.dt));
                loads.push(l);
                states.push(s);
            }
            loss += (dot(s.v, s.v) + radius * radius * dot(s.w, s.w)) / m;
            finals.push((s.v, s.w));
            if grad {
                self.backward(points, radius, &states, &loads, m, &mut grads);
            }
        }
        StabilityEval {
            loss,
            final_velocities: finals,
            grads,
        }
    }

    fn backward(
        &self,
        points: &[ContactPoint],
        radius: f64,
        states: &[State],
        loads: &[StepLoad],
        m: f64,
        grads: &mut [ContactPointGrad],
    ) {
        let inv_inertia = 1.0 / (0.4 * radius * radius);
        let lever_max = points.iter().map(|p| norm(p.lever)).fold(0.0, f64::max);
        let dt = self.dt;
        let last = states[self.steps];
        let mut lx = [0.0; 3];
        let mut lth = [0.0; 3];
        let mut lv = scale(last.v, 2.0 / m);
        let mut lw = scale(last.w, 2.0 * radius * radius / m);
        let (mut leak_f, mut leak_t) = ([0.0; 3], [0.0; 3]);
        for k in (0..self.steps).rev() {
            let s = &states[k];
            let l = &loads[k];
            let v_tot = add(lv, scale(lx, dt));
            let w_tot = add(lw, scale(lth, dt));
            let f_bar = scale(v_tot, dt);
            let t_bar = scale(w_tot, dt * inv_inertia);
            let wn = l.normaliser;
            let w_bar = -(dot(f_bar, l.force) + dot(t_bar, l.torque)) / (wn * wn);
            leak_f = add(leak_f, scale(f_bar, 1.0 / wn));
            leak_t = add(leak_t, scale(t_bar, 1.0 / wn));
            let (mut nx, mut nth, mut nv, mut nw) = (lx, lth, v_tot, w_tot);
            let reach = -(norm(s.x) + norm(s.theta) * lever_max);
            for (p, g) in points.iter().zip(grads.iter_mut()) {
                if p.penetration <= reach {
                    break;
                }
                let u = add(s.x, cross(s.theta, p.lever));
                let phi = p.penetration + dot(p.normal, u);
                let vp = add(s.v, cross(s.w, p.lever));
                let force_bar = scale(add(f_bar, cross(t_bar, p.lever)), 1.0 / wn);
                if phi <= 0.0 {
                    continue;
                }
                let adj = self.contact.adjoint(phi, p.normal, vp, force_bar, w_bar);
                g.penetration += adj.phi;
                g.normal = add(g.normal, add(adj.normal, scale(u, adj.phi)));
                let u_bar = scale(p.normal, adj.phi);
                nx = add(nx, u_bar);
                nth = add(nth, cross(p.lever, u_bar));
                nv = add(nv, adj.velocity);
                nw = add(nw, cross(p.lever, adj.velocity));
                let lever_bar = add(
                    add(cross(u_bar, s.theta), cross(adj.velocity, s.w)),
                    scale(cross(adj.force, t_bar), 1.0 / wn),
                );
                g.lever = add(g.lever, lever_bar);
            }
            lx = nx;
            lth = nth;
            lv = nv;
            lw = nw;
        }
        let r = self.contact.leak;
        if r > 0.0 {
            for (p, g) in points.iter().zip(grads.iter_mut()) {
                if p.penetration > 0.0 {
                    continue;
                }
                let psi_bar = -self.contact.stiffness
                    * (dot(p.normal, leak_f) + dot(cross(p.lever, p.normal), leak_t));
                if psi_bar < 0.0 {
                    g.penetration_leak += r * psi_bar;
                }
            }
        }
    }
}
