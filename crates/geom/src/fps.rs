//! Farthest point sampling (FPS): a well-spread subset of a point cloud.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{GeomError, Result};

/// Indices of `k` points chosen by farthest point sampling, in selection order.
///
/// The first index is drawn uniformly with ChaCha8 from `seed`; each next one maximises the
/// distance to the already chosen set, `argmax_i min_{j ∈ S} |p_i - p_j|` (ties: the lowest index).
/// Deterministic for a given seed. Cost `O(N k)` time, `O(N)` memory.
/// Errors when `k > points.len()`; `k = 0` gives an empty vector.
pub fn fps(points: &[[f32; 3]], k: usize, seed: u64) -> Result<Vec<usize>> {
    let n = points.len();
    if k > n {
        return Err(GeomError::InvalidArgument(format!(
            "farthest point sampling: k = {k} exceeds the {n} points"
        )));
    }
    if k == 0 {
        return Ok(Vec::new());
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut chosen = Vec::with_capacity(k);
    let mut current = rng.random_range(0..n);
    let mut min_d2 = vec![f32::INFINITY; n];
    for _ in 0..k {
        chosen.push(current);
        let c = points[current];
        let mut best = (f32::NEG_INFINITY, 0usize);
        for (i, (p, m)) in points.iter().zip(min_d2.iter_mut()).enumerate() {
            let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if d2 < *m {
                *m = d2;
            }
            if *m > best.0 {
                best = (*m, i);
            }
        }
        current = best.1;
    }
    Ok(chosen)
}
