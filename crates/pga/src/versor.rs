//! [`Versor`]s (elements of Pin(3,0,1)) and their action on multivectors (the sandwich product).
//!
//! A versor is a product of `k` vectors (planes), `u = v1 v2 ... vk`; it is even or odd with `k`.
//! It acts by the twisted sandwich
//! `rho_u(x) = u x u^-1` for even `u` (rotations, translations, screw motions) and
//! `rho_u(x) = u x^ u^-1` for odd `u` (reflections, rotoreflections), `x^` the grade involution.
//! `rho` is an algebra automorphism: it commutes with the geometric and outer products, the
//! reference-scaled join and the grade projections, and preserves the inner product.

use crate::embed;
use crate::error::PgaError;
use crate::multivector::Multivector;
use crate::real::Real;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// An element of Pin(3,0,1) with its parity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Versor<T: Real> {
    mv: Multivector<T>,
    odd: bool,
}

impl<T: Real> Versor<T> {
    /// The identity.
    pub fn identity() -> Self {
        Self {
            mv: embed::scalar(T::ONE),
            odd: false,
        }
    }

    /// Wraps a multivector known to be a versor of the given parity.
    ///
    /// Errors when the multivector has parts of the other parity beyond `1e-6` of its size, or
    /// when its norm `<u ~u>_0` vanishes (then it has no inverse).
    pub fn from_multivector(mv: Multivector<T>, odd: bool) -> Result<Self, PgaError> {
        let wrong = if odd { mv.even() } else { mv.odd() };
        let scale = mv.max_abs().to_f64().max(1e-300);
        if wrong.max_abs().to_f64() > 1e-6 * scale {
            return Err(PgaError::Degenerate {
                what: "versor",
                detail: format!("declared {} but has a {} part", parity(odd), parity(!odd)),
            });
        }
        let v = Self { mv, odd };
        let invertible = v.norm_squared().abs().to_f64() > 1e-300;
        if !invertible {
            return Err(PgaError::Degenerate {
                what: "versor",
                detail: "zero norm <u ~u>_0, not invertible".to_string(),
            });
        }
        Ok(v)
    }

    /// The translation by `t`.
    pub fn translation(t: [T; 3]) -> Self {
        Self {
            mv: embed::translation(t),
            odd: false,
        }
    }

    /// The rotation of a quaternion `(qx, qy, qz, qw)` (normalised first).
    pub fn rotation(q: [T; 4]) -> Result<Self, PgaError> {
        Ok(Self {
            mv: embed::rotation_from_quaternion(q)?,
            odd: false,
        })
    }

    /// The rotation of a 3x3 rotation matrix.
    pub fn rotation_matrix(r: [[T; 3]; 3]) -> Result<Self, PgaError> {
        Ok(Self {
            mv: embed::rotation_from_matrix(r)?,
            odd: false,
        })
    }

    /// The rigid motion `p -> R p + t`: the motor `T(t) R(q)` (rotation first, then translation).
    pub fn rigid(q: [T; 4], t: [T; 3]) -> Result<Self, PgaError> {
        Ok(Self::translation(t).compose(&Self::rotation(q)?))
    }

    /// The reflection in the plane with normal `n` through `p` (normal normalised first).
    pub fn reflection(normal: [T; 3], through: [T; 3]) -> Result<Self, PgaError> {
        Ok(Self {
            mv: embed::reflection(normal, through)?,
            odd: true,
        })
    }

    /// The underlying multivector.
    pub fn multivector(&self) -> &Multivector<T> {
        &self.mv
    }

    /// Whether this is an odd versor (an orientation-reversing motion).
    pub fn is_odd(&self) -> bool {
        self.odd
    }

    /// `<u ~u>_0`, which is `prod |v_i|^2` over the Euclidean parts of the factors.
    pub fn norm_squared(&self) -> T {
        self.mv.geometric_product(&self.mv.reverse())[0]
    }

    /// The inverse `u^-1 = ~u / <u ~u>_0`.
    pub fn inverse(&self) -> Self {
        Self {
            mv: self.mv.reverse().scale(T::ONE / self.norm_squared()),
            odd: self.odd,
        }
    }

    /// The composition `self o other`: acting with the result equals acting with `other`, then `self`.
    pub fn compose(&self, other: &Self) -> Self {
        Self {
            mv: self.mv.geometric_product(&other.mv),
            odd: self.odd ^ other.odd,
        }
    }

    /// The twisted sandwich `rho_u(x)`.
    pub fn apply(&self, x: &Multivector<T>) -> Multivector<T> {
        let inner = if self.odd { x.involute() } else { *x };
        self.mv
            .geometric_product(&inner)
            .geometric_product(&self.inverse().mv)
    }

    /// Acts on a Euclidean point: embeds, applies, extracts.
    pub fn apply_point(&self, p: [T; 3]) -> [T; 3] {
        embed::extract_point(&self.apply(&embed::point(p)))
    }

    /// Acts on a free vector (a direction): rotates it and, for odd versors, reflects it. The
    /// result is the physical vector (the sign the twisted sandwich puts on ideal points is undone).
    pub fn apply_direction(&self, d: [T; 3]) -> [T; 3] {
        let out = embed::extract_direction(&self.apply(&embed::direction(d)));
        if self.odd {
            out.map(|v| -v)
        } else {
            out
        }
    }

    /// Draws a random element of Pin(3,0,1) as GATr's tests do: the number of reflections uniform
    /// in `0..=4`, each a plane with `(e0, e1, e2, e3)` coefficients iid standard normal, divided
    /// by the norm of its Euclidean part (so `v^2 = 1` and the plane has a random offset).
    pub fn random_pin<R: Rng + ?Sized>(rng: &mut R) -> Self {
        let k = rng.random_range(0..=4);
        Self::random_reflections(rng, k)
    }

    /// Draws a random element of Spin(3,0,1) (0, 2 or 4 reflections): rotations, translations and
    /// screw motions, i.e. SE(3).
    pub fn random_spin<R: Rng + ?Sized>(rng: &mut R) -> Self {
        let k = 2 * rng.random_range(0..=2);
        Self::random_reflections(rng, k)
    }

    /// Draws an element of Spin(3,0,1) that is never the identity (4 reflections): a generic
    /// screw motion, for tests that must not pass on the identity.
    pub fn random_motion<R: Rng + ?Sized>(rng: &mut R) -> Self {
        Self::random_reflections(rng, 4)
    }

    /// The product of `k` random unit planes.
    pub fn random_reflections<R: Rng + ?Sized>(rng: &mut R, k: usize) -> Self {
        let mut u = Self::identity();
        for _ in 0..k {
            u = u.compose(&Self::random_plane(rng));
        }
        u
    }

    /// A uniformly random rotation about the origin (Haar measure on SO(3)).
    pub fn random_rotation<R: Rng + ?Sized>(rng: &mut R) -> Self {
        loop {
            let q: [f64; 4] = core::array::from_fn(|_| StandardNormal.sample(rng));
            if let Ok(v) = Self::rotation(q.map(T::from_f64)) {
                return v;
            }
        }
    }

    /// A translation with iid normal components of standard deviation `scale`.
    pub fn random_translation<R: Rng + ?Sized>(rng: &mut R, scale: f64) -> Self {
        let t: [f64; 3] = core::array::from_fn(|_| {
            let z: f64 = StandardNormal.sample(rng);
            scale * z
        });
        Self::translation(t.map(T::from_f64))
    }

    fn random_plane<R: Rng + ?Sized>(rng: &mut R) -> Self {
        loop {
            let c: [f64; 4] = core::array::from_fn(|_| StandardNormal.sample(rng));
            let n = (c[1] * c[1] + c[2] * c[2] + c[3] * c[3]).sqrt();
            if n > 1e-6 {
                let mut mv = Multivector::zero();
                for (i, v) in c.iter().enumerate() {
                    mv[1 + i] = T::from_f64(v / n);
                }
                return Self { mv, odd: true };
            }
        }
    }
}

fn parity(odd: bool) -> &'static str {
    if odd {
        "odd"
    } else {
        "even"
    }
}
