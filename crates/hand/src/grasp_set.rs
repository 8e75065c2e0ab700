//! A batch of grasps of one hand, stored flat.

use std::ops::Index;

use crate::error::{HandError, Result};
use crate::grasp::Grasp;

/// Grasps of a hand with `dof` joint coordinates: `len()` rows of
/// `[translation (3), rot6d (6), joints (dof)]` ([`Grasp`]'s flat layout), stored in one
/// contiguous buffer so that batched code (forward kinematics, the physics loss, the network)
/// takes them without copying.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GraspSet {
    dof: usize,
    values: Vec<f64>,
}

impl GraspSet {
    /// No grasps of a hand with `dof` joints.
    pub fn new(dof: usize) -> Self {
        GraspSet {
            dof,
            values: Vec::new(),
        }
    }

    /// The grasps whose rows lie back to back in `values` (a multiple of `9 + dof` floats).
    pub fn from_flat(dof: usize, values: Vec<f64>) -> Result<Self> {
        let width = 9 + dof;
        if !values.len().is_multiple_of(width) {
            return Err(HandError::shape(
                "grasp batch",
                format!("a multiple of {width} floats ([t 3, r6 6, q {dof}] per grasp)"),
                format!("{} floats", values.len()),
            ));
        }
        Ok(GraspSet { dof, values })
    }

    /// The grasps `rows`, each of `9 + dof` floats.
    pub fn from_rows<R: AsRef<[f64]>>(
        dof: usize,
        rows: impl IntoIterator<Item = R>,
    ) -> Result<Self> {
        let mut set = GraspSet::new(dof);
        for row in rows {
            set.push(row.as_ref())?;
        }
        Ok(set)
    }

    /// Joint coordinates per grasp.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Floats per grasp, `9 + dof`.
    pub fn width(&self) -> usize {
        9 + self.dof
    }

    /// Number of grasps.
    pub fn len(&self) -> usize {
        self.values.len() / self.width()
    }

    /// Whether there are no grasps.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Grasp `i`, if there is one.
    pub fn get(&self, i: usize) -> Option<&[f64]> {
        let w = self.width();
        self.values.get(i * w..(i + 1) * w)
    }

    /// Grasp `i` as a [`Grasp`], if there is one.
    pub fn grasp(&self, i: usize) -> Option<Grasp> {
        self.get(i).map(|v| Grasp {
            translation: [v[0], v[1], v[2]],
            rot6d: [v[3], v[4], v[5], v[6], v[7], v[8]],
            joints: v[9..].to_vec(),
        })
    }

    /// The grasps in order.
    pub fn iter(&self) -> std::slice::ChunksExact<'_, f64> {
        self.values.chunks_exact(self.width())
    }

    /// The grasps in order, mutably.
    pub fn iter_mut(&mut self) -> std::slice::ChunksExactMut<'_, f64> {
        let w = self.width();
        self.values.chunks_exact_mut(w)
    }

    /// Appends `grasp` (`9 + dof` floats).
    pub fn push(&mut self, grasp: &[f64]) -> Result<()> {
        if grasp.len() != self.width() {
            return Err(HandError::shape(
                "grasp",
                format!("{} floats ([t 3, r6 6, q {}])", self.width(), self.dof),
                format!("{} floats", grasp.len()),
            ));
        }
        self.values.extend_from_slice(grasp);
        Ok(())
    }

    /// Appends every grasp of `other` (a set of the same hand).
    pub fn extend(&mut self, other: &GraspSet) -> Result<()> {
        if other.dof != self.dof {
            return Err(HandError::shape(
                "grasp batch",
                format!("grasps of {} joints", self.dof),
                format!("grasps of {} joints", other.dof),
            ));
        }
        self.values.extend_from_slice(&other.values);
        Ok(())
    }

    /// The grasps at `indices`, in that order; `None` when an index is out of range.
    pub fn select(&self, indices: &[usize]) -> Option<GraspSet> {
        let mut out = GraspSet::new(self.dof);
        for &i in indices {
            out.values.extend_from_slice(self.get(i)?);
        }
        Some(out)
    }

    /// The first `n` grasps (all of them when there are fewer).
    pub fn truncate(&mut self, n: usize) {
        let w = self.width();
        self.values.truncate(n * w);
    }

    /// All floats, grasp after grasp.
    pub fn as_flat(&self) -> &[f64] {
        &self.values
    }
}

impl Index<usize> for GraspSet {
    type Output = [f64];

    /// Grasp `i`; panics when `i >= len()`, like a slice.
    fn index(&self, i: usize) -> &[f64] {
        let w = self.width();
        &self.values[i * w..(i + 1) * w]
    }
}

impl<'a> IntoIterator for &'a GraspSet {
    type Item = &'a [f64];
    type IntoIter = std::slice::ChunksExact<'a, f64>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_and_flat_agree_and_bad_shapes_are_refused() {
        let rows: Vec<_> = (0..3)
            .map(|k| (0..11).map(|i| (10 * k + i) as f64).collect::<Vec<_>>())
            .collect();
        let set = GraspSet::from_rows(2, &rows).unwrap();
        assert_eq!((set.len(), set.width(), set.dof()), (3, 11, 2));
        assert!(set.iter().eq(rows.iter().map(Vec::as_slice)));
        assert_eq!(&set[1], rows[1].as_slice());
        assert_eq!(set.grasp(2).unwrap().to_vec(), rows[2]);
        let picked = set.select(&[2, 0]).unwrap();
        assert_eq!(
            (&picked[0], &picked[1]),
            (rows[2].as_slice(), rows[0].as_slice())
        );
        assert!(set.select(&[3]).is_none());
        let flat = GraspSet::from_flat(2, set.as_flat().to_vec()).unwrap();
        assert_eq!(flat, set);
        assert!(GraspSet::from_flat(2, vec![0.0; 12]).is_err());
        assert!(GraspSet::from_rows(2, [vec![0.0; 10]]).is_err());
        let mut other = GraspSet::new(3);
        assert!(other.extend(&set).is_err());
        other.push(&[0.0; 12]).unwrap();
        assert_eq!(other.len(), 1);
        let mut short = set.clone();
        short.truncate(1);
        assert_eq!((short.len(), &short[0]), (1, rows[0].as_slice()));
        assert!(GraspSet::new(24).is_empty());
    }
}
