//! The 16 basis blades of G(3,0,1) in GATr's order (GATr reference code: `gatr/primitives/`).
//!
//! Blades are grouped by grade and sorted lexicographically inside a grade:
//! `1, e0, e1, e2, e3, e01, e02, e03, e12, e13, e23, e012, e013, e023, e123, e0123`.
//! Each blade is identified by a 4-bit mask, bit `i` standing for the basis vector `e_i`.

/// Number of components of a multivector.
pub const DIM: usize = 16;

/// Bit masks of the blades in GATr order (bit 0 = e0, ..., bit 3 = e3).
pub const MASKS: [u8; DIM] = [
    0b0000, 0b0001, 0b0010, 0b0100, 0b1000, 0b0011, 0b0101, 0b1001, 0b0110, 0b1010, 0b1100, 0b0111,
    0b1011, 0b1101, 0b1110, 0b1111,
];

/// Human-readable blade names, for messages and tables.
pub const NAMES: [&str; DIM] = [
    "1", "e0", "e1", "e2", "e3", "e01", "e02", "e03", "e12", "e13", "e23", "e012", "e013", "e023",
    "e123", "e0123",
];

/// Square of each basis vector: `e0^2 = 0`, `e1^2 = e2^2 = e3^2 = +1`.
pub const METRIC: [i8; 4] = [0, 1, 1, 1];

/// Index of the scalar blade.
pub const SCALAR: usize = 0;
/// Index of `e0`.
pub const E0: usize = 1;
/// Index of `e123`, the homogeneous coordinate of an embedded point.
pub const E123: usize = 14;
/// Index of the pseudoscalar `e0123`.
pub const E0123: usize = 15;

/// Index ranges of the five grades.
pub const GRADE_RANGES: [core::ops::Range<usize>; 5] = [0..1, 1..5, 5..11, 11..15, 15..16];

/// The blades without `e0`: the support of the invariant inner product (GATr reference code:
/// `gatr/primitives/invariants.py`).
pub const NON_IDEAL: [usize; 8] = [0, 2, 3, 4, 8, 9, 10, 14];

/// Grade of a blade index.
pub const fn grade(index: usize) -> usize {
    MASKS[index].count_ones() as usize
}

/// Whether the blade contains `e0` (an ideal blade).
pub const fn has_e0(index: usize) -> bool {
    MASKS[index] & 1 == 1
}

/// Blade index of a mask. Every 4-bit mask is a blade, so this is total.
pub const fn index_of_mask(mask: u8) -> usize {
    let mut i = 0;
    while i < DIM {
        if MASKS[i] == mask & 0b1111 {
            return i;
        }
        i += 1;
    }
    unreachable!()
}

/// Sign of the reversal `~x` on a blade of grade k: `(-1)^(k(k-1)/2)`.
pub const fn reverse_sign(index: usize) -> i8 {
    let k = grade(index);
    if (k * (k.saturating_sub(1)) / 2).is_multiple_of(2) {
        1
    } else {
        -1
    }
}

/// Sign of the grade involution `x^` on a blade of grade k: `(-1)^k`.
pub const fn involution_sign(index: usize) -> i8 {
    if grade(index).is_multiple_of(2) {
        1
    } else {
        -1
    }
}

/// Product of two basis blades from the basis rule: the result blade is `a XOR b`, the sign
/// counts the swaps needed to sort the concatenated vectors (for each vector of `a`, the vectors
/// of `b` strictly below it), and every shared vector contributes its metric factor.
///
/// Returns `(result mask, coefficient)` with the coefficient in `{-1, 0, +1}`.
pub const fn blade_product(a: u8, b: u8) -> (u8, i8) {
    let mut swaps = 0u32;
    let mut bit = 0;
    while bit < 4 {
        if a & (1 << bit) != 0 {
            swaps += (b & ((1u8 << bit) - 1)).count_ones();
        }
        bit += 1;
    }
    let mut coef: i8 = if swaps.is_multiple_of(2) { 1 } else { -1 };
    let common = a & b;
    let mut bit = 0;
    while bit < 4 {
        if common & (1 << bit) != 0 {
            coef *= METRIC[bit];
        }
        bit += 1;
    }
    (a ^ b, coef)
}
