//! [`Multivector`]: an element of G(3,0,1) and the algebra's operations on it.

use crate::blade::{self, DIM};
use crate::error::PgaError;
use crate::real::Real;
use crate::tables::{self, Term};
use core::ops::{Add, Index, IndexMut, Mul, Neg, Sub};

/// A multivector of G(3,0,1): 16 coefficients in GATr's blade order ([`crate::blade`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Multivector<T: Real>(pub [T; DIM]);

impl<T: Real> Default for Multivector<T> {
    fn default() -> Self {
        Self::zero()
    }
}

/// `out = sum over terms of sign * x[left] * y[right]`: every bilinear product of the algebra.
#[inline(always)]
pub(crate) fn apply_terms<T: Real>(terms: &[Term], x: &[T; DIM], y: &[T; DIM]) -> [T; DIM] {
    let mut out = [T::ZERO; DIM];
    for t in terms {
        let v = x[t.left as usize] * y[t.right as usize];
        if t.sign > 0 {
            out[t.out as usize] += v;
        } else {
            out[t.out as usize] -= v;
        }
    }
    out
}

impl<T: Real> Multivector<T> {
    /// The zero multivector.
    pub fn zero() -> Self {
        Self([T::ZERO; DIM])
    }

    /// The multivector with coefficient `value` on blade `index` (panics if `index >= 16`;
    /// blade indices are program constants, never user input).
    pub fn basis(index: usize, value: T) -> Self {
        let mut c = [T::ZERO; DIM];
        c[index] = value;
        Self(c)
    }

    /// Builds a multivector from a slice of exactly 16 coefficients.
    pub fn from_slice(values: &[T]) -> Result<Self, PgaError> {
        let coeffs: [T; DIM] = values.try_into().map_err(|_| PgaError::Length {
            what: "multivector",
            expected: DIM,
            got: values.len(),
        })?;
        Ok(Self(coeffs))
    }

    /// The coefficients.
    pub fn coeffs(&self) -> &[T; DIM] {
        &self.0
    }

    /// Converts every coefficient to another scalar type.
    pub fn cast<U: Real>(&self) -> Multivector<U> {
        Multivector(self.0.map(|v| U::from_f64(v.to_f64())))
    }

    /// Multiplies every coefficient by `s`.
    pub fn scale(&self, s: T) -> Self {
        Self(self.0.map(|v| v * s))
    }

    /// The geometric product `self * other` (192 sparse terms).
    pub fn geometric_product(&self, other: &Self) -> Self {
        Self(apply_terms(&tables::GEOMETRIC_PRODUCT, &self.0, &other.0))
    }

    /// The outer (wedge) product `self ^ other` (81 sparse terms).
    pub fn outer(&self, other: &Self) -> Self {
        Self(apply_terms(&tables::OUTER_PRODUCT, &self.0, &other.0))
    }

    /// GATr's invariant inner product `<~x y>_0`: the plain dot product over the 8 blades
    /// without e0, all signs `+` (GATr reference code: `gatr/primitives/invariants.py`).
    pub fn inner(&self, other: &Self) -> T {
        let mut s = T::ZERO;
        for &i in &blade::NON_IDEAL {
            s += self.0[i] * other.0[i];
        }
        s
    }

    /// `sqrt(max(<x, x>, 0))`; zero on purely ideal elements.
    pub fn norm(&self) -> T {
        let n = self.inner(self);
        if n > T::ZERO {
            n.sqrt()
        } else {
            T::ZERO
        }
    }

    /// The full-algebra squared magnitude `<~x x>_0` (same as `inner(self, self)`).
    pub fn norm_squared(&self) -> T {
        self.inner(self)
    }

    /// The sum of squares of the e0 components: the "ideal norm" squared, used to normalise
    /// purely ideal elements such as directions (points at infinity).
    pub fn ideal_norm_squared(&self) -> T {
        let mut s = T::ZERO;
        for i in 0..DIM {
            if blade::has_e0(i) {
                s += self.0[i] * self.0[i];
            }
        }
        s
    }

    /// GATr's dual, the right complement: `J(x)[i] = F[i] x[15 - i]`, so that `B ^ J(B) = e0123`.
    /// Not equivariant on its own; `J(J(x))` is the grade involution.
    pub fn dual(&self) -> Self {
        Self(core::array::from_fn(|i| {
            let v = self.0[DIM - 1 - i];
            if tables::DUAL_SIGN[i] > 0 {
                v
            } else {
                -v
            }
        }))
    }

    /// The inverse of [`Multivector::dual`] (the left complement): `undual(dual(x)) = x`.
    pub fn undual(&self) -> Self {
        self.dual().involute()
    }

    /// GATr's equivariant join `ref_e123 * J(J(x) ^ J(y))` (GATr reference code:
    /// `gatr/primitives/dual.py`, equivariant join). The factor is the
    /// e123 component of a reference multivector that transforms with the data, which turns the
    /// sign picked up under reflections into full Pin(3,0,1) equivariance.
    pub fn join(&self, other: &Self, reference: &Self) -> Self {
        self.join_kernel(other).scale(reference.0[blade::E123])
    }

    /// The join without the reference factor, `J(J(x) ^ J(y))` (81 sparse terms): only
    /// Spin(3,0,1)-equivariant; it changes sign under odd versors.
    pub fn join_kernel(&self, other: &Self) -> Self {
        Self(apply_terms(&tables::JOIN, &self.0, &other.0))
    }

    /// The textbook regressive product `x v y = J^-1(J(x) ^ J(y))`.
    pub fn regressive(&self, other: &Self) -> Self {
        self.dual().outer(&other.dual()).undual()
    }

    /// Reversal `~x`: sign `(-1)^(k(k-1)/2)` on grade k.
    pub fn reverse(&self) -> Self {
        Self(core::array::from_fn(|i| {
            if blade::reverse_sign(i) > 0 {
                self.0[i]
            } else {
                -self.0[i]
            }
        }))
    }

    /// Grade involution `x^`: sign `(-1)^k` on grade k.
    pub fn involute(&self) -> Self {
        Self(core::array::from_fn(|i| {
            if blade::involution_sign(i) > 0 {
                self.0[i]
            } else {
                -self.0[i]
            }
        }))
    }

    /// The grade-`k` part `<x>_k` (zero for `k > 4`).
    pub fn grade(&self, k: usize) -> Self {
        Self(core::array::from_fn(|i| {
            if blade::grade(i) == k {
                self.0[i]
            } else {
                T::ZERO
            }
        }))
    }

    /// The even part (grades 0, 2, 4).
    pub fn even(&self) -> Self {
        Self(core::array::from_fn(|i| {
            if blade::grade(i).is_multiple_of(2) {
                self.0[i]
            } else {
                T::ZERO
            }
        }))
    }

    /// The odd part (grades 1, 3).
    pub fn odd(&self) -> Self {
        Self(core::array::from_fn(|i| {
            if blade::grade(i) % 2 == 1 {
                self.0[i]
            } else {
                T::ZERO
            }
        }))
    }

    /// Largest absolute coefficient.
    pub fn max_abs(&self) -> T {
        self.0
            .iter()
            .fold(T::ZERO, |m, v| if v.abs() > m { v.abs() } else { m })
    }

    /// Whether every coefficient is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
}

impl<T: Real> Index<usize> for Multivector<T> {
    type Output = T;
    fn index(&self, i: usize) -> &T {
        &self.0[i]
    }
}

impl<T: Real> IndexMut<usize> for Multivector<T> {
    fn index_mut(&mut self, i: usize) -> &mut T {
        &mut self.0[i]
    }
}

impl<T: Real> Add for Multivector<T> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self(core::array::from_fn(|i| self.0[i] + o.0[i]))
    }
}

impl<T: Real> Sub for Multivector<T> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self(core::array::from_fn(|i| self.0[i] - o.0[i]))
    }
}

impl<T: Real> Neg for Multivector<T> {
    type Output = Self;
    fn neg(self) -> Self {
        Self(self.0.map(|v| -v))
    }
}

/// `a * b` is the geometric product.
impl<T: Real> Mul for Multivector<T> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        self.geometric_product(&o)
    }
}
