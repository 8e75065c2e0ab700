//! `TrainingGrasps`: an object-agnostic control for the comparison. It never looks at the
//! object's shape: each sample is a grasp of a random training object, moved from that object's
//! cloud centroid to the query cloud's centroid (the frame every model of the comparison works
//! in), orientation and joints unchanged. Its score is what a benchmark gives a generator that
//! ignores the object, so a model's margin over it is what the model's conditioning earns.

use crate::error::{BaselineError, Result};
use crate::generator::GraspGenerator;
use hand::GraspSet;
use model::data::RawObject;
use model::normalise::centroid;
use rand::{Rng, SeedableRng};

/// Training grasps, each relative to its own object's cloud centroid.
pub struct TrainingGrasps {
    grasps: GraspSet,
    cloud_points: usize,
}

impl TrainingGrasps {
    /// The grasps of `objects` (each needs a cloud, from which its centroid is taken), to be
    /// placed on clouds of `cloud_points` points.
    pub fn new(objects: &[RawObject], cloud_points: usize) -> Result<Self> {
        let dof = objects.first().map_or(0, |o| o.grasps.dof());
        let mut grasps = GraspSet::new(dof);
        for o in objects.iter().filter(|o| !o.grasps.is_empty()) {
            if o.cloud.is_empty() {
                return Err(BaselineError::Config {
                    what: "training grasps".into(),
                    message: format!("object {} has grasps but no cloud", o.name),
                });
            }
            let c = centroid(&o.cloud);
            let mut moved = o.grasps.clone();
            for g in moved.iter_mut() {
                for k in 0..3 {
                    g[k] -= c[k];
                }
            }
            grasps.extend(&moved)?;
        }
        if grasps.is_empty() {
            return Err(BaselineError::Config {
                what: "training grasps".into(),
                message: "no grasps to draw from".into(),
            });
        }
        Ok(TrainingGrasps {
            grasps,
            cloud_points,
        })
    }
}

impl GraspGenerator for TrainingGrasps {
    fn name(&self) -> &str {
        "training-grasps"
    }

    fn parameter_count(&self) -> usize {
        0
    }

    fn cloud_points(&self) -> usize {
        self.cloud_points
    }

    /// `n` grasps drawn uniformly (with replacement) with `seed`, centred on `cloud`'s centroid.
    fn sample(&self, cloud: &[[f64; 3]], n: usize, seed: u64) -> Result<GraspSet> {
        if cloud.is_empty() {
            return Err(BaselineError::Shape {
                what: "object cloud".into(),
                expected: "at least one point".into(),
                found: "none".into(),
            });
        }
        let c = centroid(cloud);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut out = GraspSet::new(self.grasps.dof());
        for _ in 0..n {
            let mut g = self.grasps[rng.random_range(0..self.grasps.len())].to_vec();
            for k in 0..3 {
                g[k] += c[k];
            }
            out.push(&g)?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(name: &str, offset: f64, grasps: &[Vec<f64>]) -> RawObject {
        RawObject {
            name: name.into(),
            cloud: vec![[offset - 1.0, 0.0, 0.0], [offset + 1.0, 0.0, 0.0]],
            grasps: GraspSet::from_rows(24, grasps).unwrap(),
        }
    }

    #[test]
    fn grasps_move_from_their_object_to_the_query_cloud() {
        let g = |x: f64| {
            let mut v = vec![0.0; 33];
            v[0] = x;
            v[3] = 1.0;
            v[7] = 1.0;
            v[20] = 0.3;
            v
        };
        let control = TrainingGrasps::new(
            &[object("a", 5.0, &[g(5.5)]), object("b", -2.0, &[g(-2.5)])],
            2,
        )
        .unwrap();
        let cloud = [[10.0, 1.0, 0.0], [10.0, 3.0, 0.0]];
        let out = control.sample(&cloud, 50, 7).unwrap();
        assert_eq!(out.len(), 50);
        let mut seen = [false; 2];
        for s in &out {
            // offsets from the centroid (10, 2, 0) are those from each grasp's own object
            let dx = s[0] - 10.0;
            assert!((dx - 0.5).abs() < 1e-12 || (dx + 0.5).abs() < 1e-12, "{dx}");
            seen[usize::from(dx < 0.0)] = true;
            assert_eq!((s[1], s[2]), (2.0, 0.0));
            assert_eq!(&s[3..], &g(0.0)[3..]);
        }
        assert_eq!(seen, [true, true]);
        assert_eq!(out, control.sample(&cloud, 50, 7).unwrap());
        assert!(control.sample(&[], 1, 0).is_err());
    }

    #[test]
    fn no_grasps_or_no_cloud_is_an_error() {
        assert!(TrainingGrasps::new(&[], 2).is_err());
        let mut o = object("a", 0.0, &[vec![0.0; 33]]);
        o.cloud.clear();
        let err = TrainingGrasps::new(&[o], 2).err().expect("refused");
        assert!(err.to_string().contains("no cloud"), "{err}");
    }
}
