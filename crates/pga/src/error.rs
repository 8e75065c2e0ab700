//! Errors of the algebra layer.

use thiserror::Error;

/// What went wrong when building algebra objects from user data.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PgaError {
    /// A slice had the wrong number of elements.
    #[error("{what}: expected {expected} values, got {got}")]
    Length {
        /// What was being built.
        what: &'static str,
        /// The required length (or a multiple of it, for batches).
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// Two batched operands disagree in size.
    #[error("{what}: operands hold {left} and {right} values; they must match")]
    Mismatch {
        /// The operation.
        what: &'static str,
        /// Length of the first operand.
        left: usize,
        /// Length of the second operand.
        right: usize,
    },
    /// A quantity that must be non-zero (a quaternion, a plane normal, a versor norm) is zero.
    #[error("{what}: {detail}")]
    Degenerate {
        /// What was being built.
        what: &'static str,
        /// Why it cannot be built.
        detail: String,
    },
}
