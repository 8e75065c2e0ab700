//! Holding against gravity with bounded, friction-limited contact forces: a contact wrench-space
//! quality in the spirit of BODex (Chen et al., 2024), for the `strict` test's real object mass,
//! friction and actuator torques.
//!
//! For contacts `i` at `x_i` with outward object normals `n_i`, a contact force `f_i` pushes into
//! the object with normal part `c_i = -f_i·n_i` and tangential part `t_i = f_i + c_i n_i`; it is
//! admissible when it lies in the friction cone and under the contact's force limit,
//! `K_i = {‖t_i‖ ≤ μ c_i, c_i ≤ F_i}`. A contact pressed by a torque-saturated drive (a finger
//! the `strict` squeeze closes: its drive asks for far more than the actuator gives) cannot choose
//! its normal force, which is then exactly `F_i`: `K_i = {‖t_i‖ ≤ μ F_i, c_i = F_i}`; the palm,
//! held by the wrist's unsaturated drives, can. Under gravity along each of the six axis
//! directions `d_k` (and, when a contact is driven, under no load, where the squeeze alone must
//! balance) the forces must supply the wrench `b_k = [-m g d_k; 0]` about the centre of mass `c`:
//!
//! `E_hold = 1/L Σ_k min_{f_i ∈ K_i} ‖A f - b_k‖² / (m g)²`, `A f = [Σ f_i; Σ (x_i - c) × f_i / ρ]`
//!
//! over the `L` loads (`ρ` turns torques into forces): 0 when every load can be held, 1 when no
//! contact force is available at all. Each inner problem is a small second-order-cone least-squares problem, solved by
//! accelerated projected gradient (FISTA) with the exact projection onto the capped cone.
//!
//! Gradient (envelope theorem, at the optimal forces): with the forces fixed in a frame that turns
//! with the normal (`δf_i = (n_i × δn_i) × f_i`, which leaves `K_i` invariant) and the residual
//! `r_k = [r_f; r_τ] = A f* - b_k`, `h_i = r_f + (r_τ / ρ) × (x_i - c)`:
//! `∂/∂x_i ½‖r_k‖² = f_i × r_τ / ρ` through the lever arm and `∂/∂n_i ½‖r_k‖² = (f_i × h_i) × n_i`
//! through the normal.

use geom::vec3::{add, cross, dot, norm, scale, sub, Vec3};
use geom::{MassProperties, Mesh};
use serde::{Deserialize, Serialize};
use sim::protocol::{Load, Protocol};

/// The load and the friction the contacts must hold against.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HoldTarget {
    /// Object centre of mass (m, the energy's frame).
    pub center: Vec3,
    /// Object mass (kg).
    pub mass_kg: f64,
    /// Gravitational acceleration (m/s²).
    pub gravity: f64,
    /// Friction coefficient of the cone.
    pub friction: f64,
    /// Length that turns torques into forces (m): about the object's radius.
    pub length_m: f64,
    /// Projected-gradient iterations per direction.
    pub iterations: usize,
}

/// Projected-gradient iterations of [`HoldTarget::of_mesh`]: the residual is within about 1% of
/// its optimum on the hand's contacts, which is what the annealer's proposals need.
pub const DEFAULT_ITERATIONS: usize = 40;

impl HoldTarget {
    /// The `strict` test's load on `mesh` (`None` for a mesh that bounds no volume): its mass at the
    /// protocol's density and its friction and gravity, about the solid's centre of mass, with the
    /// radius of gyration as the torque length.
    pub fn of_mesh(mesh: &Mesh) -> Option<HoldTarget> {
        let mass = MassProperties::of(mesh)?;
        let params = Protocol::Strict.params(0);
        let gravity = match params.load {
            Load::Acceleration(a) => a,
            Load::ForcePerVolume(f) => f / params.object_density,
        };
        let spread: f64 = (0..3).map(|a| mass.second_moment[a][a]).sum();
        Some(HoldTarget {
            center: mass.centroid,
            mass_kg: params.object_density * mass.volume,
            gravity,
            friction: params.friction,
            length_m: (spread / mass.volume).sqrt(),
            iterations: DEFAULT_ITERATIONS,
        })
    }
}

/// One contact of the quality: position, outward object normal, largest normal force (N), and
/// whether a torque-saturated drive presses it (then its normal force is exactly `max_force`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldContact {
    pub x: Vec3,
    pub normal: Vec3,
    pub max_force: f64,
    pub driven: bool,
}

/// The quality and its derivatives with respect to each contact's position and normal.
#[derive(Debug, Clone, PartialEq)]
pub struct HoldValue {
    pub value: f64,
    /// `∂E/∂x_i` through the lever arms (the normals held fixed).
    pub d_position: Vec<Vec3>,
    /// `∂E/∂n_i` (the positions held fixed).
    pub d_normal: Vec<Vec3>,
}

/// The six load directions.
const DIRECTIONS: [Vec3; 6] = [
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, -1.0],
];

/// The projection of `f` onto `K = {‖t‖ ≤ μ c, c ≤ F}` (`c = -f·n`, `t = f + c n`): onto the cone
/// along the ray `(1, μ)` of the `(c, ‖t‖)` plane, and onto the cap disk `c = F` when the cone's
/// projection lies above it.
fn project(f: Vec3, n: Vec3, mu: f64, max_force: f64, driven: bool) -> Vec3 {
    let c = -dot(f, n);
    let t = add(f, scale(n, c));
    let s = norm(t);
    if driven {
        let t = if s > mu * max_force {
            scale(t, mu * max_force / s)
        } else {
            t
        };
        return sub(t, scale(n, max_force));
    }
    let (c, t) = if s <= mu * c {
        (c, t)
    } else if mu * s <= -c {
        (0.0, [0.0; 3])
    } else {
        let a = (c + mu * s) / (1.0 + mu * mu);
        (a, scale(t, mu * a / s))
    };
    if c <= max_force {
        return sub(t, scale(n, c));
    }
    let s = norm(t);
    let t = if s > mu * max_force {
        scale(t, mu * max_force / s)
    } else {
        t
    };
    sub(t, scale(n, max_force))
}

/// `A f` for forces `f` at lever arms `arms`.
fn wrench(forces: &[Vec3], arms: &[Vec3], inv_length: f64) -> [f64; 6] {
    let mut w = [0.0; 6];
    for (f, r) in forces.iter().zip(arms) {
        let tq = cross(*r, *f);
        for a in 0..3 {
            w[a] += f[a];
            w[3 + a] += tq[a] * inv_length;
        }
    }
    w
}

/// The optimal forces of one direction's problem, `min_{f ∈ K} ½‖A f - b‖²`.
fn solve(
    contacts: &[HoldContact],
    arms: &[Vec3],
    target: &HoldTarget,
    b: &[f64; 6],
    step: f64,
) -> Vec<Vec3> {
    let inv = 1.0 / target.length_m;
    let mut f: Vec<Vec3> = contacts
        .iter()
        .map(|c| {
            if c.driven {
                scale(c.normal, -c.max_force)
            } else {
                [0.0; 3]
            }
        })
        .collect();
    let mut y = f.clone();
    let mut momentum = 1.0f64;
    for _ in 0..target.iterations {
        let w = wrench(&y, arms, inv);
        let r: [f64; 6] = std::array::from_fn(|a| w[a] - b[a]);
        let (rf, rt) = ([r[0], r[1], r[2]], [r[3] * inv, r[4] * inv, r[5] * inv]);
        let next_momentum = 0.5 * (1.0 + (1.0 + 4.0 * momentum * momentum).sqrt());
        let beta = (momentum - 1.0) / next_momentum;
        for (i, c) in contacts.iter().enumerate() {
            let g = add(rf, cross(rt, arms[i]));
            let fi = project(
                sub(y[i], scale(g, step)),
                c.normal,
                target.friction,
                c.max_force,
                c.driven,
            );
            y[i] = add(fi, scale(sub(fi, f[i]), beta));
            f[i] = fi;
        }
        momentum = next_momentum;
    }
    f
}

/// `E_hold` of `contacts` and its derivatives (see the module docs).
pub fn hold_quality(target: &HoldTarget, contacts: &[HoldContact]) -> HoldValue {
    let k = contacts.len();
    let mut out = HoldValue {
        value: 0.0,
        d_position: vec![[0.0; 3]; k],
        d_normal: vec![[0.0; 3]; k],
    };
    let weight = target.mass_kg * target.gravity;
    if k == 0 || weight <= 0.0 {
        out.value = if weight > 0.0 { 1.0 } else { 0.0 };
        return out;
    }
    let inv = 1.0 / target.length_m;
    let arms: Vec<Vec3> = contacts.iter().map(|c| sub(c.x, target.center)).collect();
    // ‖A‖₂² ≤ ‖A‖_F² = Σ_i (3 + 2 ‖r_i‖² / ρ²): a safe step for the projected gradient.
    let lipschitz: f64 = arms
        .iter()
        .map(|r| 3.0 + 2.0 * dot(*r, *r) * inv * inv)
        .sum();
    let step = 1.0 / lipschitz;
    let driven = contacts.iter().any(|c| c.driven);
    let loads: Vec<Vec3> = driven
        .then_some([0.0; 3])
        .into_iter()
        .chain(DIRECTIONS)
        .collect();
    let scale_value = 1.0 / (loads.len() as f64 * weight * weight);
    for d in loads {
        let b = [
            -weight * d[0],
            -weight * d[1],
            -weight * d[2],
            0.0,
            0.0,
            0.0,
        ];
        let f = solve(contacts, &arms, target, &b, step);
        let w = wrench(&f, &arms, inv);
        let r: [f64; 6] = std::array::from_fn(|a| w[a] - b[a]);
        out.value += r.iter().map(|v| v * v).sum::<f64>() * scale_value;
        let (rf, rt) = ([r[0], r[1], r[2]], [r[3] * inv, r[4] * inv, r[5] * inv]);
        let g = 2.0 * scale_value;
        for (i, c) in contacts.iter().enumerate() {
            let h = add(rf, cross(rt, arms[i]));
            out.d_position[i] = add(out.d_position[i], scale(cross(f[i], rt), g));
            out.d_normal[i] = add(out.d_normal[i], scale(cross(cross(f[i], h), c.normal), g));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target(mass: f64, iterations: usize) -> HoldTarget {
        HoldTarget {
            center: [0.0; 3],
            mass_kg: mass,
            gravity: 9.81,
            friction: 1.0,
            length_m: 0.05,
            iterations,
        }
    }

    fn pinch(max_force: f64, driven: bool) -> Vec<HoldContact> {
        vec![
            HoldContact {
                x: [0.04, 0.0, 0.0],
                normal: [1.0, 0.0, 0.0],
                max_force,
                driven,
            },
            HoldContact {
                x: [-0.04, 0.0, 0.0],
                normal: [-1.0, 0.0, 0.0],
                max_force,
                driven,
            },
        ]
    }

    #[test]
    fn projection_lands_in_the_capped_cone_and_keeps_points_inside() {
        let n = [0.0, 0.0, 1.0];
        let inside = [0.1, 0.2, -1.0];
        assert_eq!(project(inside, n, 1.0, 2.0, false), inside);
        // Beyond the cap, inside the cone: onto the cap plane.
        let p = project([0.1, 0.0, -3.0], n, 1.0, 2.0, false);
        assert!((p[2] + 2.0).abs() < 1e-12 && (p[0] - 0.1).abs() < 1e-12);
        // Pulling away from the surface: the apex.
        assert_eq!(project([0.0, 0.0, 1.0], n, 1.0, 2.0, false), [0.0; 3]);
        // Purely tangential: onto the cone's ray, halfway for μ = 1.
        let p = project([1.0, 0.0, 0.0], n, 1.0, 2.0, false);
        assert!((p[0] - 0.5).abs() < 1e-12 && (p[2] + 0.5).abs() < 1e-12);
        // A driven contact presses with exactly its force, friction clipped to the cone.
        let p = project([3.0, 0.0, 1.0], n, 1.0, 2.0, true);
        assert!((p[2] + 2.0).abs() < 1e-12 && (p[0] - 2.0).abs() < 1e-12);
    }

    /// An antipodal pinch of a 1 kg object: forces of at least its weight hold every direction;
    /// a limit `F` below it leaves the residual `m g - F` in the two directions along the pinch axis
    /// (in the four across it friction needs only `m g / 2` per contact).
    #[test]
    fn antipodal_pinch_matches_the_analytic_residual() {
        let t = target(1.0, 4000);
        let weight = 9.81;
        assert!(hold_quality(&t, &pinch(12.0, false)).value < 1e-8);
        let limit = 6.0;
        let expected = 2.0 * (weight - limit) * (weight - limit) / (6.0 * weight * weight);
        let got = hold_quality(&t, &pinch(limit, false)).value;
        assert!((got - expected).abs() < 1e-6, "{got} vs {expected}");
        assert!((hold_quality(&t, &[]).value - 1.0).abs() < 1e-12);
    }

    /// The same pinch pressed by saturated drives: the squeeze balances itself and friction
    /// (`μ F` per contact) holds the four loads across the pinch, but the fixed normal forces
    /// cannot answer the two along it, which stay whole: `E = 2 / 7` over the seven loads.
    #[test]
    fn driven_pinch_cannot_answer_loads_along_its_axis() {
        let t = target(1.0, 4000);
        let got = hold_quality(&t, &pinch(6.0, true)).value;
        assert!((got - 2.0 / 7.0).abs() < 1e-6, "{got}");
        // Unequal drives do not balance even without a load.
        let mut uneven = pinch(6.0, true);
        uneven[1].max_force = 3.0;
        let lone = (3.0f64 / 9.81).powi(2) / 7.0;
        assert!(hold_quality(&t, &uneven).value > 2.0 / 7.0 + 0.5 * lone);
    }

    /// The envelope gradients against central differences of the value (f64, converged solves).
    #[test]
    fn gradients_match_finite_differences() {
        let t = target(0.8, 20000);
        let normal = |v: Vec3| scale(v, 1.0 / norm(v));
        let contacts = vec![
            HoldContact {
                x: [0.035, 0.01, -0.005],
                normal: normal([1.0, 0.3, -0.2]),
                max_force: 5.0,
                driven: true,
            },
            HoldContact {
                x: [-0.03, 0.015, 0.01],
                normal: normal([-1.0, 0.4, 0.3]),
                max_force: 4.0,
                driven: false,
            },
            HoldContact {
                x: [0.0, -0.04, 0.005],
                normal: normal([0.1, -1.0, 0.2]),
                max_force: 3.0,
                driven: true,
            },
        ];
        let base = hold_quality(&t, &contacts);
        assert!(base.value > 1e-3, "the limits must bind: {}", base.value);
        let size: f64 = base
            .d_position
            .iter()
            .chain(&base.d_normal)
            .map(|g| norm(*g))
            .sum();
        assert!(size > 1e-2, "the gradient must not vanish: {size}");
        let h = 1e-6;
        for i in 0..contacts.len() {
            for a in 0..3 {
                let moved = |sign: f64| {
                    let mut c = contacts.clone();
                    c[i].x[a] += sign * h;
                    hold_quality(&t, &c).value
                };
                let fd_x = (moved(1.0) - moved(-1.0)) / (2.0 * h);
                assert!(
                    (fd_x - base.d_position[i][a]).abs() < 1e-4 * (1.0 + fd_x.abs()),
                    "x: contact {i} axis {a}: {fd_x} vs {}",
                    base.d_position[i][a]
                );
                // The normal's derivative is taken on the sphere: compare tangential parts.
                let n = contacts[i].normal;
                let e = [0, 1, 2].map(|b| if b == a { 1.0 } else { 0.0 });
                let tangential = sub(e, scale(n, n[a]));
                let analytic = dot(base.d_normal[i], tangential);
                let fd_t = {
                    let mut plus = contacts.clone();
                    let mut minus = contacts.clone();
                    plus[i].normal = normal(add(n, scale(tangential, h)));
                    minus[i].normal = normal(sub(n, scale(tangential, h)));
                    (hold_quality(&t, &plus).value - hold_quality(&t, &minus).value) / (2.0 * h)
                };
                assert!(
                    (fd_t - analytic).abs() < 1e-4 * (1.0 + fd_t.abs()),
                    "n: contact {i} axis {a}: {fd_t} vs {analytic}"
                );
            }
        }
    }
}
