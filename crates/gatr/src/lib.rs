//! GATr's equivariant layers on candle tensors with autograd (GATR_NOTES.md sections 3 to 7).
//!
//! Multivectors are tensors `[..., channels, 16]` in GATr's blade order; every layer also carries
//! auxiliary scalars `[..., scalar_channels]`, which meet the multivectors only through their
//! scalar component. The hot paths are custom ops with hand-written backward passes
//! ([`ops`]): the sparse geometric product and join, the sparse equivariant linear map and a
//! fused attention. They accept `F32` and `F64` CPU tensors.
//!
//! * [`EquiLinear`]: the 9 equivariant basis maps plus scalar channels;
//! * [`GeometricBilinear`]: geometric product and equivariant join of learned projections;
//! * [`SelfAttention`], [`CrossAttention`]: inner-product + distance attention;
//! * [`EquiLayerNorm`], [`gated_gelu`], [`GeoMlp`], [`GatrBlock`], [`CrossAttentionBlock`], [`Gatr`];
//! * [`downsample`]: farthest point sampling + kNN max-pool;
//! * [`ParamStore`]: seeded parameters behind a `VarBuilder`.

pub mod init;
pub mod linear;
pub mod ops;
mod shape;

pub use init::ParamStore;
pub use linear::{EquiLinear, LinearDims, LinearInit};
