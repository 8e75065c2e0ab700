//! GATr's equivariant layers on candle tensors with autograd (Brehmer et al. 2023; GATr reference
//! code: `gatr/layers/`).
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
//! * [`EquiLayerNorm`], [`gated_gelu`], [`GeoMlp`]: norm, nonlinearity, MLP;
//! * [`GatrBlock`], [`CrossAttentionBlock`], [`Gatr`]: blocks and the network;
//! * [`downsample`]: farthest point sampling + kNN max-pool;
//! * [`chirality`]: the pseudoscalar input that breaks mirror symmetry;
//! * [`ParamStore`]: seeded parameters behind a `VarBuilder`;
//! * [`threads`]: one worker pool for candle's element-wise ops and the custom ops.

pub mod attention;
pub mod bilinear;
pub mod block;
pub mod chirality;
pub mod config;
pub mod downsample;
pub mod init;
pub mod linear;
pub mod mlp;
pub mod net;
pub mod nonlinearity;
pub mod norm;
pub mod ops;
pub mod reference;
mod shape;
pub mod threads;

pub use attention::{CrossAttention, SelfAttention};
pub use bilinear::{BilinearDims, GeometricBilinear};
pub use block::{CrossAttentionBlock, GatrBlock};
pub use config::GatrConfig;
pub use init::ParamStore;
pub use linear::{EquiLinear, LinearDims, LinearInit};
pub use mlp::GeoMlp;
pub use net::{Gatr, GatrInput, NetDims};
pub use nonlinearity::gated_gelu;
pub use norm::EquiLayerNorm;
