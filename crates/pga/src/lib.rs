//! Projective geometric algebra G(3,0,1), the algebra of GATr and of GAGrasp's equivariance.
//!
//! * [`blade`]: the 16 basis blades in GATr's order and the basis rule;
//! * [`tables`]: the structure constants, generated at compile time from the basis rule;
//! * [`Multivector`]: products (geometric, outer, inner), dual, join, reverse, involution, grades;
//! * [`embed`]: scalars, pseudoscalars, points, directions, planes, translations, rotations;
//! * [`Versor`]: Pin(3,0,1) elements, their twisted-sandwich action and random sampling;
//! * [`equivariant`]: the 9 equivariant linear maps, distance features, layer norm (references for GATr);
//! * [`kernel`]: batched sparse products for tensors of multivectors.
//!
//! Everything is generic over [`Real`] (`f32` and `f64`). NaN propagates: no operation checks
//! for it, and a NaN coefficient spreads to every output component that depends on it.

pub mod blade;
pub mod embed;
pub mod equivariant;
mod error;
pub mod kernel;
mod multivector;
mod real;
pub mod selfcheck;
pub mod tables;
mod versor;

pub use error::PgaError;
pub use kernel::{BatchReal, Product};
pub use multivector::Multivector;
pub use real::Real;
pub use versor::Versor;
