//! The penalty contact law between one static hand point and the moving object, with its reverse mode.
//!
//! A hand point at penetration `φ` (padding included, positive inside the padded object), with the
//! object's outward unit normal `n` there and the velocity `v_p` of the object's material point under it,
//! pushes on the (unit-mass) object with
//!
//! * normal force `−f n`, `f = k ψ(φ) s⁺(1 + c φ̇)`, `φ̇ = n · v_p` (approach speed): a penalty spring
//!   with Hunt–Crossley damping (the damping is proportional to the penetration, so the force is
//!   continuous at first touch, unlike Grasp'D's `k_d min(v_n, 0)` gate). `ψ` is the hinge `max(φ, 0)`
//!   with a quadratic onset over `δ_s` (`ψ = φ²/2δ_s` for `0 < φ < δ_s`, `φ - δ_s/2` beyond), and
//!   `s⁺(x) = (x + √(x² + ε²))/2` (`ε = 0.1`) a smooth `max(x, 0)` that stops a fast-separating
//!   contact from pulling;
//! * smooth Coulomb friction `−μ f k_f v_t / √(k_f² |v_t|² + μ² f²)`, `v_t = v_p − φ̇ n`: it saturates
//!   at `μ f` (Coulomb) and is viscous with coefficient `k_f` at low slip, which keeps the explicit step
//!   stable (Grasp'D's `min(k_f |v_t|, μ f)`, made smooth);
//! * a contact weight `w(φ) = smoothstep(φ / δ_w)` that counts it in the normaliser `W` of
//!   [`crate::StabilityLoss`].
//!
//! Every piece is C¹ in `(φ, n, v_p)` except at `φ = 0`, where only the (C¹) onset joins zero.
//!
//! The leaky gradient for points out of contact is in [`crate::StabilityLoss`]; `leak` is its fraction.

use geom::vec3::{add, dot, scale, sub, Vec3};

use crate::error::{DiffPhysError, Result};

/// Smoothing width of `s⁺`.
const SOFT_MAX_EPS: f64 = 0.1;

/// Parameters of the contact law (forces per unit object mass).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactModel {
    /// `k` (s⁻²): normal stiffness per unit mass, before division by the contact normaliser `W`.
    pub stiffness: f64,
    /// `c` (s/m): Hunt–Crossley damping.
    pub damping: f64,
    /// `μ`: Coulomb friction coefficient.
    pub friction: f64,
    /// `k_f` (s⁻¹): viscous limit of friction at low slip.
    pub friction_viscosity: f64,
    /// `δ_s` (m): width of the quadratic force onset.
    pub onset: f64,
    /// `δ_w` (m): penetration at which a contact counts fully in `W`.
    pub count_width: f64,
    /// `r`: leaky-gradient fraction for points out of contact (Fast-Grasp'D: 0.1).
    pub leak: f64,
}

impl Default for ContactModel {
    fn default() -> Self {
        ContactModel {
            stiffness: 1.0e5,
            damping: 1.0,
            friction: 1.0,
            friction_viscosity: 100.0,
            onset: 5.0e-4,
            count_width: 1.0e-3,
            leak: 0.1,
        }
    }
}

/// The force and weight of one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForce {
    /// Force on the object (per unit mass, before the `1/W` normalisation).
    pub force: Vec3,
    /// `w(φ)`.
    pub weight: f64,
}

/// Adjoints of one contact's inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactAdjoint {
    /// `∂L/∂φ`.
    pub phi: f64,
    /// `∂L/∂n`.
    pub normal: Vec3,
    /// `∂L/∂v_p`.
    pub velocity: Vec3,
    /// The forward force, recomputed.
    pub force: Vec3,
}

#[inline]
fn soft_max(x: f64) -> (f64, f64) {
    let r = (x * x + SOFT_MAX_EPS * SOFT_MAX_EPS).sqrt();
    (0.5 * (x + r), 0.5 * (1.0 + x / r))
}

impl ContactModel {
    /// Checks every parameter (finite, positive where a division needs it).
    pub fn validate(&self) -> Result<()> {
        let checks: [(&'static str, f64, bool); 7] = [
            ("contact.stiffness", self.stiffness, self.stiffness >= 0.0),
            ("contact.damping", self.damping, self.damping >= 0.0),
            ("contact.friction", self.friction, self.friction >= 0.0),
            (
                "contact.friction_viscosity",
                self.friction_viscosity,
                self.friction_viscosity > 0.0,
            ),
            ("contact.onset", self.onset, self.onset > 0.0),
            (
                "contact.count_width",
                self.count_width,
                self.count_width > 0.0,
            ),
            ("contact.leak", self.leak, (0.0..=1.0).contains(&self.leak)),
        ];
        for (field, v, ok) in checks {
            if !(v.is_finite() && ok) {
                return Err(DiffPhysError::config(field, format!("{v} is out of range")));
            }
        }
        Ok(())
    }

    /// `ψ(φ)` and `ψ'(φ)`.
    #[inline]
    pub fn onset_ramp(&self, phi: f64) -> (f64, f64) {
        if phi <= 0.0 {
            (0.0, 0.0)
        } else if phi < self.onset {
            (0.5 * phi * phi / self.onset, phi / self.onset)
        } else {
            (phi - 0.5 * self.onset, 1.0)
        }
    }

    /// `w(φ)` and `w'(φ)`.
    #[inline]
    pub fn count_weight(&self, phi: f64) -> (f64, f64) {
        let x = phi / self.count_width;
        if x <= 0.0 {
            (0.0, 0.0)
        } else if x < 1.0 {
            (
                x * x * (3.0 - 2.0 * x),
                6.0 * x * (1.0 - x) / self.count_width,
            )
        } else {
            (1.0, 0.0)
        }
    }

    /// Force and weight of a contact at penetration `phi`, normal `n`, material velocity `vp`.
    #[inline]
    pub fn force(&self, phi: f64, n: Vec3, vp: Vec3) -> ContactForce {
        if phi <= 0.0 {
            return ContactForce {
                force: [0.0; 3],
                weight: 0.0,
            };
        }
        let rate = dot(n, vp);
        let vt = sub(vp, scale(n, rate));
        let (psi, _) = self.onset_ramp(phi);
        let (h, _) = soft_max(1.0 + self.damping * rate);
        let f = self.stiffness * psi * h;
        let kf = self.friction_viscosity;
        let mu = self.friction;
        let s = (kf * kf * dot(vt, vt) + mu * mu * f * f).sqrt();
        let tangential = if s > 0.0 { mu * kf * f / s } else { 0.0 };
        ContactForce {
            force: add(scale(n, -f), scale(vt, -tangential)),
            weight: self.count_weight(phi).0,
        }
    }

    /// Reverse mode of [`ContactModel::force`]: given `∂L/∂force` and `∂L/∂weight` (zero out of contact).
    #[inline]
    pub fn adjoint(
        &self,
        phi: f64,
        n: Vec3,
        vp: Vec3,
        force_bar: Vec3,
        weight_bar: f64,
    ) -> ContactAdjoint {
        let rate = dot(n, vp);
        let vt = sub(vp, scale(n, rate));
        let kf = self.friction_viscosity;
        let mu = self.friction;
        if phi <= 0.0 {
            return ContactAdjoint {
                phi: 0.0,
                normal: [0.0; 3],
                velocity: [0.0; 3],
                force: [0.0; 3],
            };
        }
        let (psi, dpsi) = self.onset_ramp(phi);
        let (h, dh) = soft_max(1.0 + self.damping * rate);
        let f = self.stiffness * psi * h;
        let vt2 = dot(vt, vt);
        let s = (kf * kf * vt2 + mu * mu * f * f).sqrt();
        let a = mu * kf;
        let tangential = a * f / s;
        let force = add(scale(n, -f), scale(vt, -tangential));
        let vt_g = dot(vt, force_bar);
        let s3 = s * s * s;
        let f_bar = -dot(n, force_bar) - a * vt_g * kf * kf * vt2 / s3;
        let vt_bar = add(
            scale(force_bar, -tangential),
            scale(vt, a * f * kf * kf * vt_g / s3),
        );
        let mut n_bar = scale(force_bar, -f);
        let mut vp_bar = vt_bar;
        let mut rate_bar = -dot(vt_bar, n);
        n_bar = sub(n_bar, scale(vt_bar, rate));
        let psi_bar = self.stiffness * h * f_bar;
        let h_bar = self.stiffness * psi * f_bar;
        rate_bar += h_bar * dh * self.damping;
        n_bar = add(n_bar, scale(vp, rate_bar));
        vp_bar = add(vp_bar, scale(n, rate_bar));
        let (_, dw) = self.count_weight(phi);
        ContactAdjoint {
            phi: psi_bar * dpsi + weight_bar * dw,
            normal: n_bar,
            velocity: vp_bar,
            force,
        }
    }
}
