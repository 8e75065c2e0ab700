//! Structure constants of G(3,0,1), generated at compile time from the basis rule
//! (`e0^2 = 0`, `ei^2 = +1`, distinct basis vectors anticommute; see [`crate::blade::blade_product`]).
//!
//! Every bilinear map of the algebra is stored sparsely as a list of [`Term`]s,
//! `out[t.out] += t.sign * x[t.left] * y[t.right]`, in GATr's (out, left, right) index layout.
//! Nothing here is typed in by hand: the tables below are the output of `const fn`s, and the
//! term counts (192 for the geometric product, 81 for the outer product and the join) are checked
//! when the crate compiles.

use crate::blade::{blade_product, index_of_mask, DIM, MASKS};

/// One non-zero structure constant: `out[out] += sign * x[left] * y[right]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Term {
    /// Output component.
    pub out: u8,
    /// Component of the left operand.
    pub left: u8,
    /// Component of the right operand.
    pub right: u8,
    /// The constant, `+1` or `-1`.
    pub sign: i8,
}

/// Number of non-zero entries of the geometric product table: 256 blade pairs minus the 64 that share e0.
pub const GEOMETRIC_PRODUCT_TERMS: usize = 192;
/// Number of non-zero entries of the outer product table: the `3^4` pairs of disjoint blades.
pub const OUTER_PRODUCT_TERMS: usize = 81;
/// Number of non-zero entries of the join kernel `J(J(x) ^ J(y))`.
pub const JOIN_TERMS: usize = 81;

const fn product_table<const N: usize>(outer_only: bool) -> [Term; N] {
    let mut terms = [Term {
        out: 0,
        left: 0,
        right: 0,
        sign: 0,
    }; N];
    let mut n = 0;
    let mut j = 0;
    while j < DIM {
        let mut k = 0;
        while k < DIM {
            let (mask, coef) = blade_product(MASKS[j], MASKS[k]);
            let disjoint = MASKS[j] & MASKS[k] == 0;
            if coef != 0 && (!outer_only || disjoint) {
                assert!(n < N, "more non-zero structure constants than expected");
                terms[n] = Term {
                    out: index_of_mask(mask) as u8,
                    left: j as u8,
                    right: k as u8,
                    sign: coef,
                };
                n += 1;
            }
            k += 1;
        }
        j += 1;
    }
    assert!(n == N, "fewer non-zero structure constants than expected");
    terms
}

/// The geometric product `x y`: 192 terms.
pub const GEOMETRIC_PRODUCT: [Term; GEOMETRIC_PRODUCT_TERMS] = product_table(false);

/// The outer (wedge) product `x ^ y`: the geometric product restricted to disjoint blades, 81 terms.
pub const OUTER_PRODUCT: [Term; OUTER_PRODUCT_TERMS] = product_table(true);

/// Signs of GATr's dual, the right complement: `J(x)[i] = DUAL_SIGN[i] * x[15 - i]`.
///
/// Defined by `B ^ J(B) = +e0123` for every basis blade `B` (GATr reference code:
/// `gatr/primitives/dual.py`). Because the blade
/// order lists complements at mirrored positions, `J(e_j) = DUAL_SIGN[15 - j] e_(15 - j)` and the
/// sign is the outer-product sign of `e_j ^ e_(15-j)`.
pub const DUAL_SIGN: [i8; DIM] = {
    let mut signs = [0i8; DIM];
    let mut j = 0;
    while j < DIM {
        let complement = DIM - 1 - j;
        assert!(
            MASKS[j] ^ MASKS[complement] == 0b1111,
            "blade order is not complement-symmetric"
        );
        let (_, coef) = blade_product(MASKS[j], MASKS[complement]);
        signs[complement] = coef;
        j += 1;
    }
    signs
};

/// The join kernel `K(x, y) = J(J(x) ^ J(y))`, 81 terms; GATr's equivariant join multiplies it by
/// the reference's e123 component (GATr reference code: `gatr/primitives/dual.py`, equivariant
/// join).
///
/// With `J(e_j) = d_j e_(15-j)` (`d_j = DUAL_SIGN[15 - j]`), `J(e_j) ^ J(e_k)` is the outer product
/// term `s e_m` of blades `15-j` and `15-k`, and `J(s e_m) = s DUAL_SIGN[15 - m] e_(15-m)`.
pub const JOIN: [Term; JOIN_TERMS] = {
    let mut terms = [Term {
        out: 0,
        left: 0,
        right: 0,
        sign: 0,
    }; JOIN_TERMS];
    let mut n = 0;
    let mut t = 0;
    while t < OUTER_PRODUCT_TERMS {
        let o = OUTER_PRODUCT[t];
        let j = DIM - 1 - o.left as usize;
        let k = DIM - 1 - o.right as usize;
        let m = o.out as usize;
        let out = DIM - 1 - m;
        let sign =
            DUAL_SIGN[out] * DUAL_SIGN[o.left as usize] * DUAL_SIGN[o.right as usize] * o.sign;
        terms[n] = Term {
            out: out as u8,
            left: j as u8,
            right: k as u8,
            sign,
        };
        n += 1;
        t += 1;
    }
    terms
};

/// Dense `[out][left][right]` form of a sparse table, for tests and for the dense baseline.
pub fn dense(terms: &[Term]) -> Vec<[[f32; DIM]; DIM]> {
    let mut table = vec![[[0.0f32; DIM]; DIM]; DIM];
    for t in terms {
        table[t.out as usize][t.left as usize][t.right as usize] += f32::from(t.sign);
    }
    table
}
