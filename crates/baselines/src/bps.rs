//! Basis point sets (Prokudin et al. 2019, "Efficient learning on point clouds with basis point
//! sets"), the object encoding of FFHNet: a fixed set of basis points `b_1 .. b_K` drawn once,
//! uniformly in a ball, and the feature `f_k = min_i |b_k - p_i|` of a cloud `{p_i}`.

use crate::error::{BaselineError, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A fixed basis point set.
#[derive(Clone, Debug, PartialEq)]
pub struct BasisPointSet {
    points: Vec<[f32; 3]>,
}

impl BasisPointSet {
    /// `count` points uniform in the ball of radius `radius` about the origin, from ChaCha8
    /// seeded with `seed`: direction `u / |u|`, `u ~ N(0, I_3)`, and radius `radius v^(1/3)`,
    /// `v ~ U(0, 1)` (uniform volume density).
    pub fn new(count: usize, radius: f64, seed: u64) -> Result<Self> {
        if count == 0 || !(radius > 0.0 && radius.is_finite()) {
            return Err(BaselineError::config(
                "basis point set",
                format!("needs count > 0 and a positive radius, got {count}, {radius}"),
            ));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut points = Vec::with_capacity(count);
        while points.len() < count {
            let u: [f64; 3] = core::array::from_fn(|_| rng.sample(rand_distr::StandardNormal));
            let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
            let r = radius * rng.random::<f64>().cbrt();
            if n > 1e-12 {
                points.push(u.map(|v| (r * v / n) as f32));
            }
        }
        Ok(Self { points })
    }

    /// The basis points.
    pub fn points(&self) -> &[[f32; 3]] {
        &self.points
    }

    /// Number of basis points `K`.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when there are no basis points (never: construction refuses that).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// `f_k = min_i |b_k - p_i|` for each basis point (exact nearest neighbours, a k-d tree).
    pub fn features(&self, cloud: &[[f32; 3]]) -> Result<Vec<f32>> {
        if cloud.is_empty() {
            return Err(BaselineError::shape(
                "object cloud",
                "at least one point",
                "0",
            ));
        }
        let index = geom::KnnIndex::new(cloud)?;
        self.points
            .iter()
            .map(|&b| {
                let hit = index.nearest(b, 1)?;
                Ok(hit.first().map_or(f32::INFINITY, |h| h.1.sqrt()))
            })
            .collect()
    }
}
