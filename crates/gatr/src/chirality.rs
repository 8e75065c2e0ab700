//! Symmetry breaking for chiral inputs (the paper's right hand vs its mirror image).
//!
//! GATr with the data reference is E(3)-equivariant: it maps a mirrored input to the mirrored
//! output, so it cannot tell a right hand from a left one. Appending one constant channel
//! `e0123 = 1` (the pseudoscalar) to every token breaks exactly that symmetry: the pseudoscalar
//! is invariant under rotations and translations (even versors commute with it), so the network
//! stays SE(3)-equivariant, but a reflection would have to flip its sign (grade 4 of the twisted
//! sandwich) and the channel does not follow. The network can read the sign,
//! e.g. `join(c e0123, y) = ref[e123] c y^` carries `c` into every grade.

use candle_core::{Result, Tensor, D};

/// `mv [..., C, 16]` with one more channel holding the unit pseudoscalar: `[..., C + 1, 16]`.
pub fn append_pseudoscalar(mv: &Tensor) -> Result<Tensor> {
    let d = mv.dims();
    if d.len() < 2 || d[d.len() - 1] != 16 {
        candle_core::bail!("append_pseudoscalar: multivectors must be [..., C, 16], got {d:?}");
    }
    let mut e = [0.0f64; 16];
    e[pga::blade::E0123] = 1.0;
    let mut shape = d.to_vec();
    shape[d.len() - 2] = 1;
    let channel = Tensor::new(&e, mv.device())?
        .to_dtype(mv.dtype())?
        .broadcast_as(shape)?;
    Tensor::cat(&[mv, &channel], D::Minus2)
}
