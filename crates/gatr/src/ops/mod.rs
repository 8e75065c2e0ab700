//! Custom candle ops with hand-written backward passes: the sparse bilinear products
//! ([`bilinear`]), the sparse equivariant linear map ([`linear`]) and fused attention
//! ([`attention`]). They run on the CPU for `F32` and `F64` tensors.

pub mod attention;
pub mod bilinear;
pub mod linear;
mod scalar;
mod simd;

pub use scalar::Scalar;
