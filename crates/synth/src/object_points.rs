//! Object surface samples with a uniform grid over them, so that the energy's hand-primitive
//! penetration term ([`crate::energy`]) visits only the samples near each primitive instead of
//! testing every sample against every primitive.
//!
//! [`ObjectPoints::near`] returns a superset of the samples within a radius, in ascending index
//! order: a caller that applies its own distance test to them and sums in that order gets the
//! same result, bit for bit, as a loop over all samples.

use geom::vec3::Vec3;

/// Cells along each axis at most: a grid for 512 samples of a 20 cm object has cells of about
/// 1.5 cm, the size of a finger segment's bound.
const MAX_CELLS: usize = 16;

/// Surface samples and their grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectPoints {
    points: Vec<Vec3>,
    lo: Vec3,
    cell: f64,
    dims: [usize; 3],
    /// `start[c]..start[c + 1]` indexes `members` for cell `c` (x fastest).
    start: Vec<u32>,
    /// Sample indices, grouped by cell.
    members: Vec<u32>,
}

impl ObjectPoints {
    /// The samples `points` and their grid.
    pub fn new(points: Vec<Vec3>) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in &points {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        if points.is_empty() {
            (lo, hi) = ([0.0; 3], [0.0; 3]);
        }
        let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
        let cell = (extent / MAX_CELLS as f64).max(1e-6);
        let dims = [0, 1, 2].map(|a| (((hi[a] - lo[a]) / cell) as usize + 1).min(MAX_CELLS));
        let mut grid = ObjectPoints {
            points,
            lo,
            cell,
            dims,
            start: Vec::new(),
            members: Vec::new(),
        };
        let cells = dims.iter().product::<usize>();
        let of: Vec<usize> = grid
            .points
            .iter()
            .map(|p| grid.flat([0, 1, 2].map(|a| grid.index(a, p[a]))))
            .collect();
        let mut count = vec![0u32; cells + 1];
        for &c in &of {
            count[c + 1] += 1;
        }
        for c in 0..cells {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut members = vec![0u32; grid.points.len()];
        for (i, &c) in of.iter().enumerate() {
            members[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        grid.start = count;
        grid.members = members;
        grid
    }

    /// The samples.
    pub fn points(&self) -> &[Vec3] {
        &self.points
    }

    /// Into `out` (cleared first), in ascending order, the indices of every sample within
    /// `radius` of `centre`, and some farther ones (those sharing their grid cells).
    pub fn near(&self, centre: Vec3, radius: f64, out: &mut Vec<u32>) {
        out.clear();
        let mut range = [(0usize, 0usize); 3];
        for a in 0..3 {
            // a sliver more than the radius, so that no rounding leaves a sample out
            let margin = radius + 1e-9;
            let first = ((centre[a] - margin - self.lo[a]) / self.cell).floor();
            let last = ((centre[a] + margin - self.lo[a]) / self.cell).floor();
            if last < 0.0 || first >= self.dims[a] as f64 || first.is_nan() || last.is_nan() {
                return;
            }
            range[a] = (
                first.max(0.0) as usize,
                (last as usize).min(self.dims[a] - 1),
            );
        }
        for z in range[2].0..=range[2].1 {
            for y in range[1].0..=range[1].1 {
                let row = self.flat([range[0].0, y, z])..=self.flat([range[0].1, y, z]);
                // the cells of one row are consecutive, so are their members
                let members = self.start[*row.start()] as usize..self.start[row.end() + 1] as usize;
                out.extend_from_slice(&self.members[members]);
            }
        }
        // each sample lies in one cell: sorting restores the samples' order, without duplicates
        out.sort_unstable();
    }

    fn index(&self, axis: usize, v: f64) -> usize {
        (((v - self.lo[axis]) / self.cell).max(0.0) as usize).min(self.dims[axis] - 1)
    }

    fn flat(&self, [x, y, z]: [usize; 3]) -> usize {
        x + self.dims[0] * (y + self.dims[1] * z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geom::vec3::{norm, sub};
    use rand::{Rng, SeedableRng};

    #[test]
    fn near_finds_every_sample_within_the_radius_in_ascending_order() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let points: Vec<Vec3> = (0..700)
            .map(|_| [0, 1, 2].map(|a| rng.random_range(-0.1..0.1) * [1.0, 0.5, 0.2][a]))
            .collect();
        let grid = ObjectPoints::new(points.clone());
        let mut out = Vec::new();
        let mut visited = 0;
        for _ in 0..300 {
            let centre = [0, 1, 2].map(|_| rng.random_range(-0.2..0.2));
            let radius = rng.random_range(0.0..0.08);
            grid.near(centre, radius, &mut out);
            assert!(out.windows(2).all(|w| w[0] < w[1]), "ascending");
            let within: Vec<u32> = (0..points.len() as u32)
                .filter(|&i| norm(sub(points[i as usize], centre)) < radius)
                .collect();
            assert!(
                within.iter().all(|i| out.binary_search(i).is_ok()),
                "a sample within {radius} of {centre:?} is missing"
            );
            visited += out.len();
        }
        assert!(
            visited < 300 * points.len() / 4,
            "the grid should skip most samples: {visited}"
        );
    }

    #[test]
    fn degenerate_sets_are_handled() {
        let mut out = vec![7];
        ObjectPoints::new(Vec::new()).near([0.0; 3], 1.0, &mut out);
        assert!(out.is_empty());
        let one = ObjectPoints::new(vec![[0.1, 0.2, 0.3]; 3]);
        one.near([0.1, 0.2, 0.3], 0.01, &mut out);
        assert_eq!(out, vec![0, 1, 2]);
        one.near([5.0, 0.2, 0.3], 0.01, &mut out);
        assert!(out.is_empty());
        one.near([f64::NAN, 0.2, 0.3], 0.01, &mut out);
        assert!(out.is_empty());
    }
}
