//! The join's reference multivector (GATr reference code: `gatr/primitives/dual.py`, equivariant
//! join): GATr's `"data"` choice, the mean of the
//! raw network input multivectors over every axis but the first (batch) and the last. Its e123
//! component is a pseudoscalar invariant that transforms with the data, which makes the join
//! E(3)- rather than only SE(3)-equivariant.

use candle_core::{Result, Tensor, D};

/// The mean of `mv [batch, ..., 16]` over the middle axes, shaped `[batch, 1, ..., 1, 16]`.
pub fn data_reference(mv: &Tensor) -> Result<Tensor> {
    let rank = mv.rank();
    if rank < 3 || mv.dims()[rank - 1] != 16 {
        candle_core::bail!(
            "reference: multivectors must be [batch, ..., 16], got {:?}",
            mv.dims()
        );
    }
    let mut r = mv.clone();
    for axis in 1..rank - 1 {
        r = r.mean_keepdim(axis)?;
    }
    Ok(r)
}

/// The reference's e123 component, `[batch, 1, ..., 1, 1]`, the factor of the equivariant join.
pub fn join_factor(reference: &Tensor) -> Result<Tensor> {
    reference.narrow(D::Minus1, pga::blade::E123, 1)
}
