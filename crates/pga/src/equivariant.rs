//! Equivariant building blocks with a closed form in the algebra, used by GATr's layers
//! (GATr reference code: `gatr/layers/linear.py`, `gatr/primitives/attention.py`,
//! `gatr/layers/layer_norm.py`). The tensor layers implement the same maps for
//! batches; these plain versions are their reference.

use crate::blade::{self, DIM};
use crate::multivector::Multivector;
use crate::real::Real;

/// Number of Pin(3,0,1)-equivariant linear basis maps `16 -> 16`.
pub const LINEAR_BASIS_MAPS: usize = 9;

/// The 9 equivariant linear maps as dense `[map][out][in]` matrices, each divided by its
/// Frobenius norm: the grade projections `<x>_k` (k = 0..4), then the left products
/// `e0 <x>_k` (k = 0..3). Derived from the grade table and the geometric product, not typed in.
pub fn linear_basis<T: Real>() -> [[[T; DIM]; DIM]; LINEAR_BASIS_MAPS] {
    let mut maps = [[[0.0f64; DIM]; DIM]; LINEAR_BASIS_MAPS];
    for (k, map) in maps.iter_mut().take(5).enumerate() {
        for i in blade::GRADE_RANGES[k].clone() {
            map[i][i] = 1.0;
        }
    }
    let e0 = Multivector::<f64>::basis(blade::E0, 1.0);
    for k in 0..4 {
        for j in blade::GRADE_RANGES[k].clone() {
            let image = e0.geometric_product(&Multivector::basis(j, 1.0));
            for i in 0..DIM {
                maps[5 + k][i][j] = image[i];
            }
        }
    }
    maps.map(|map| {
        let norm = map.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
        map.map(|row| row.map(|v| T::from_f64(v / norm)))
    })
}

/// Applies linear basis map `a` to `x`.
pub fn apply_linear_basis<T: Real>(
    basis: &[[[T; DIM]; DIM]; LINEAR_BASIS_MAPS],
    a: usize,
    x: &Multivector<T>,
) -> Multivector<T> {
    Multivector(core::array::from_fn(|i| {
        (0..DIM).fold(T::ZERO, |s, j| s + basis[a][i][j] * x[j])
    }))
}

/// The trivector part `(e012, e013, e023, e123)` normalised by the homogeneous coordinate,
/// `t * t3 / (t3^2 + eps)` (bounded where `t3 -> 0`).
fn normalised_trivector<T: Real>(x: &Multivector<T>, eps: T) -> [T; 4] {
    let t = [x[11], x[12], x[13], x[14]];
    let s = t[3] / (t[3] * t[3] + eps);
    t.map(|v| v * s)
}

/// GATr's query distance features `phi = (|t~|^2, t~3^2, t~0 t~3, t~1 t~3, t~2 t~3)` with
/// `t~` the normalised trivector part (GATr reference code: `gatr/primitives/attention.py`).
pub fn query_distance_features<T: Real>(x: &Multivector<T>, eps: T) -> [T; 5] {
    let t = normalised_trivector(x, eps);
    [
        t[0] * t[0] + t[1] * t[1] + t[2] * t[2],
        t[3] * t[3],
        t[0] * t[3],
        t[1] * t[3],
        t[2] * t[3],
    ]
}

/// GATr's key distance features `psi = (-t~3^2, -|t~|^2, 2 t~0 t~3, 2 t~1 t~3, 2 t~2 t~3)`, so that
/// `phi(q) . psi(k) = -sum_i (q_i k_3 - q_3 k_i)^2`, which is `-|p_q - p_k|^2` for two points
/// (up to the `eps` normaliser).
pub fn key_distance_features<T: Real>(x: &Multivector<T>, eps: T) -> [T; 5] {
    let t = normalised_trivector(x, eps);
    let two = T::from_f64(2.0);
    [
        -(t[3] * t[3]),
        -(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]),
        two * t[0] * t[3],
        two * t[1] * t[3],
        two * t[2] * t[3],
    ]
}

/// GATr's equivariant layer norm over the channels of one token:
/// `y_c = x_c / sqrt(max(mean_c <x_c, x_c>, eps))` (`eps = 0.01` in GATr; a clamp, not added).
pub fn layer_norm<T: Real>(channels: &[Multivector<T>], eps: T) -> Vec<Multivector<T>> {
    if channels.is_empty() {
        return Vec::new();
    }
    let n = T::from_f64(channels.len() as f64);
    let mean = channels.iter().fold(T::ZERO, |s, c| s + c.inner(c)) / n;
    let denom = if mean > eps { mean } else { eps };
    let scale = T::ONE / denom.sqrt();
    channels.iter().map(|c| c.scale(scale)).collect()
}
