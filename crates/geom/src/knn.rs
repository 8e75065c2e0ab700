//! k-nearest-neighbour queries on a fixed point set (a kiddo k-d tree).

use std::num::NonZeroUsize;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

use crate::error::{GeomError, Result};

/// A k-d tree over a point set for exact Euclidean nearest-neighbour queries.
pub struct KnnIndex {
    tree: ImmutableKdTree<f32, 3>,
    len: usize,
}

impl KnnIndex {
    /// Builds the tree; errors on an empty or non-finite point set.
    pub fn new(points: &[[f32; 3]]) -> Result<Self> {
        if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(GeomError::InvalidArgument(format!(
                "kNN index: point {i} is not finite: {:?}",
                points[i]
            )));
        }
        let tree = ImmutableKdTree::new_from_slice(points).map_err(|e| {
            GeomError::InvalidArgument(format!("kNN index over {} points: {e:?}", points.len()))
        })?;
        Ok(KnnIndex {
            tree,
            len: points.len(),
        })
    }

    /// Number of indexed points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when no point is indexed (never: construction refuses that).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The `k` nearest indexed points to `query` as `(index, squared distance)`, nearest first.
    pub fn nearest(&self, query: [f32; 3], k: usize) -> Result<Vec<(usize, f32)>> {
        let k = self.checked_k(k)?;
        Ok(self
            .tree
            .query(&query)
            .nearest_n::<SquaredEuclidean<f32>>(k)
            .execute()
            .into_iter()
            .map(|r| (r.item as usize, r.distance))
            .collect())
    }

    /// For each query, the indices of its `k` nearest points, nearest first: a row-major `[Q, k]` array.
    /// Runs in parallel over queries.
    pub fn knn(&self, queries: &[[f32; 3]], k: usize) -> Result<Vec<usize>> {
        let kk = self.checked_k(k)?;
        Ok(queries
            .par_iter()
            .flat_map_iter(|q| {
                self.tree
                    .query(q)
                    .nearest_n::<SquaredEuclidean<f32>>(kk)
                    .execute()
                    .into_iter()
                    .map(|r| r.item as usize)
            })
            .collect())
    }

    fn checked_k(&self, k: usize) -> Result<NonZeroUsize> {
        NonZeroUsize::new(k)
            .filter(|k| k.get() <= self.len)
            .ok_or_else(|| {
                GeomError::InvalidArgument(format!(
                    "kNN: k = {k} must be in 1..={} (the indexed point count)",
                    self.len
                ))
            })
    }
}

/// Convenience: for each query, the indices of its `k` nearest `points` (row-major `[Q, k]`).
pub fn knn(points: &[[f32; 3]], queries: &[[f32; 3]], k: usize) -> Result<Vec<usize>> {
    KnnIndex::new(points)?.knn(queries, k)
}
