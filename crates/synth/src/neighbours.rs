//! Neighbourhood search: once an object has accepted grasps, most attempts start from one of them,
//! moved a little, instead of from the initial distribution ([`crate::init`]).
//!
//! A grasp that holds under `strict` with margin lies in a basin of grasps that hold too, and the
//! initial distribution finds such basins rarely (a few percent of attempts on light objects,
//! under one percent on heavy ones), so a random restart throws that knowledge away. A neighbour
//! of a kept grasp `g` is `g` turned about the object's centre of mass by an angle `θ ~ U[0,
//! θ_max]` about a uniform axis, shifted by `s ~ U[0, s_max]` along a uniform direction, each
//! joint moved by `σ ε` (`ε ~ N(0, 1)`, then clamped into its limits), and polished
//! ([`crate::polish::polish`]: the contacts nearest the surface, then DexGraspNet's annealing from
//! there with a small step), so that it settles on the surface with its own contacts. The
//! neighbour then faces exactly the acceptance a fresh attempt faces; near-duplicates of grasps
//! already kept are dropped as always (`crate::accept::near_duplicate`), so what a neighbour adds
//! is a distinct grasp.
//!
//! A share of the attempts stays fresh, so new basins keep being found. A parent is drawn by
//! lineage ([`Parents`]): a fresh grasp and every grasp descended from it form one lineage, a
//! lineage is drawn uniformly and then one of its grasps, so that each basin found gets the same
//! share of neighbours, however early it was found (drawing uniformly among all kept grasps lets
//! the first lineage crowd out the rest, as in a Pólya urn, and the set's joint diversity falls),
//! and neighbours of neighbours walk each basin. Which grasps are kept before a chunk is itself
//! deterministic (the chunks before it), so the job stays resumable and shardable bit for bit.

use geom::vec3::Vec3;
use hand::pose::IDENTITY;
use hand::{HandModel, Pose};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::energy::GraspEnergy;
use crate::error::{Result, SynthError};
use crate::init::{random_unit, InitConfig};
use crate::margin::turned;
use crate::optim::OptResult;
use crate::polish::{polish, PolishConfig};

/// How neighbours are drawn and polished.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NeighbourSearch {
    /// Probability that an attempt starts from a kept grasp, once the object has one.
    pub share: f64,
    /// Largest turn about the object's centre of mass (degrees).
    pub turn_deg: f64,
    /// Largest shift of the hand (m).
    pub shift_m: f64,
    /// Standard deviation of each joint's move (rad).
    pub joint_sigma: f64,
    /// The polish: annealing steps, initial step (m, rad), start temperature and the probability
    /// per step and contact of a switch.
    pub steps: usize,
    pub step_size: f64,
    pub start_temperature: f64,
    pub switch_probability: f64,
}

impl Default for NeighbourSearch {
    /// Three attempts in four from a kept grasp, moved by up to 15 degrees and 1 cm, joints by
    /// 0.05 rad, and the polish's defaults ([`PolishConfig`]). Measured with the `neighbours`
    /// example (the synthesis README, "Neighbourhood search").
    fn default() -> Self {
        let polish = PolishConfig::default();
        NeighbourSearch {
            share: 0.75,
            turn_deg: 15.0,
            shift_m: 0.01,
            joint_sigma: 0.05,
            steps: polish.steps,
            step_size: polish.step_size,
            start_temperature: polish.start_temperature,
            switch_probability: polish.switch_probability,
        }
    }
}

/// The grasps an object kept so far, grouped by lineage: the fresh grasp each descends from.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Parents<'a> {
    pub grasps: Vec<&'a [f64]>,
    /// Positions in `grasps` of the members of each lineage, in order of their roots.
    pub lineages: Vec<Vec<usize>>,
}

impl<'a> Parents<'a> {
    /// The kept `grasps` with the parent of each (`parents[i] < i`, `None` for a fresh grasp).
    pub fn new(grasps: Vec<&'a [f64]>, parents: &[Option<usize>]) -> Result<Self> {
        if grasps.len() != parents.len() {
            return Err(SynthError::InvalidArgument(format!(
                "{} kept grasps but {} parents",
                grasps.len(),
                parents.len()
            )));
        }
        let mut lineages: Vec<Vec<usize>> = Vec::new();
        let mut lineage_of: Vec<usize> = Vec::with_capacity(parents.len());
        for (i, parent) in parents.iter().enumerate() {
            let lineage = match *parent {
                None => {
                    lineages.push(Vec::new());
                    lineages.len() - 1
                }
                Some(p) if p < i => lineage_of[p],
                Some(p) => {
                    return Err(SynthError::InvalidArgument(format!(
                        "kept grasp {i} names parent {p}, which is not an earlier kept grasp"
                    )))
                }
            };
            lineage_of.push(lineage);
            lineages[lineage].push(i);
        }
        Ok(Parents { grasps, lineages })
    }
}

impl NeighbourSearch {
    /// Whether this attempt starts from a kept grasp, and from which of `parents`: a lineage
    /// uniformly, then one of its grasps uniformly.
    pub fn draw_parent(&self, parents: &Parents, rng: &mut impl Rng) -> Option<usize> {
        if parents.lineages.is_empty() || rng.random::<f64>() >= self.share {
            return None;
        }
        let lineage = &parents.lineages[rng.random_range(0..parents.lineages.len())];
        Some(lineage[rng.random_range(0..lineage.len())])
    }

    /// `parent` (a stored grasp) turned about `centre`, shifted, its joints moved (see the module
    /// docs).
    pub fn perturb(
        &self,
        hand: &HandModel,
        parent: &[f64],
        centre: Vec3,
        rng: &mut impl Rng,
    ) -> Vec<f64> {
        let axis = random_unit(rng);
        let angle = self.turn_deg.to_radians() * rng.random::<f64>();
        let direction = random_unit(rng);
        let shift = self.shift_m * rng.random::<f64>();
        let mut g = Pose {
            rotation: IDENTITY,
            translation: direction.map(|c| c * shift),
        }
        .carry_grasp(&turned(parent, axis, angle, centre));
        for q in &mut g[9..] {
            *q += self.joint_sigma * rng.sample::<f64, _>(StandardNormal);
        }
        hand.limits().clamp(&mut g[9..]);
        g
    }

    /// A neighbour of `parent`: perturbed and polished on `energy` with the contacts of `init`.
    pub fn neighbour(
        &self,
        energy: &GraspEnergy,
        init: &InitConfig,
        parent: &[f64],
        centre: Vec3,
        rng: &mut impl Rng,
    ) -> Result<OptResult> {
        let start = self.perturb(&energy.hand.model, parent, centre, rng);
        let config = PolishConfig {
            steps: self.steps,
            step_size: self.step_size,
            start_temperature: self.start_temperature,
            switch_probability: self.switch_probability,
            contacts: init.contacts,
            contact_rule: init.contact_rule,
            ..PolishConfig::default()
        };
        polish(energy, &start, &config, rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geom::vec3::{dot, sub};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn stored_grasp(hand: &HandModel) -> Vec<f64> {
        let mut g = vec![0.03, -0.02, 0.25, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        g.extend(hand.limits().midpoint());
        g
    }

    fn points(hand: &HandModel, g: &[f64]) -> Vec<Vec3> {
        let poses = hand.link_poses(g).unwrap();
        hand.surface()
            .points
            .iter()
            .map(|p| poses[p.link].apply(p.local))
            .collect()
    }

    #[test]
    fn a_pure_turn_keeps_every_hand_point_at_its_distance_from_the_centre() {
        let hand = HandModel::shadowhand().unwrap();
        let search = NeighbourSearch {
            shift_m: 0.0,
            joint_sigma: 0.0,
            ..NeighbourSearch::default()
        };
        let parent = stored_grasp(&hand);
        let centre = [0.01, 0.02, -0.03];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..8 {
            let child = search.perturb(&hand, &parent, centre, &mut rng);
            assert_eq!(child[9..], parent[9..]);
            let (a, b) = (points(&hand, &parent), points(&hand, &child));
            for (p, q) in a.iter().zip(&b) {
                let (dp, dq) = (sub(*p, centre), sub(*q, centre));
                let r = dot(dp, dp).sqrt();
                assert!((r - dot(dq, dq).sqrt()).abs() < 1e-9);
                // A turn by at most 15 degrees moves a point r from the axis by at most
                // 2 r sin(7.5 degrees).
                let d = sub(*p, *q);
                assert!(dot(d, d).sqrt() <= 2.0 * r * 7.5f64.to_radians().sin() + 1e-9);
            }
        }
    }

    #[test]
    fn shifts_and_joint_moves_stay_within_their_bounds() {
        let hand = HandModel::shadowhand().unwrap();
        let search = NeighbourSearch {
            turn_deg: 0.0,
            ..NeighbourSearch::default()
        };
        let parent = stored_grasp(&hand);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let limits = hand.limits();
        let mut joint_moves = Vec::new();
        for _ in 0..64 {
            let child = search.perturb(&hand, &parent, [0.0; 3], &mut rng);
            let d = sub(
                [child[0], child[1], child[2]],
                [parent[0], parent[1], parent[2]],
            );
            assert!(dot(d, d).sqrt() <= search.shift_m + 1e-12);
            assert_eq!(child[3..9], parent[3..9]);
            for (j, (c, p)) in child[9..].iter().zip(&parent[9..]).enumerate() {
                assert!(*c >= limits.lower[j] && *c <= limits.upper[j]);
                joint_moves.push(c - p);
            }
        }
        let n = joint_moves.len() as f64;
        let rms = (joint_moves.iter().map(|m| m * m).sum::<f64>() / n).sqrt();
        assert!(
            (rms - search.joint_sigma).abs() < 0.2 * search.joint_sigma,
            "{rms}"
        );
    }

    #[test]
    fn lineages_follow_the_parents_back_to_their_fresh_roots() {
        let g = [0.0; 33];
        let parents = [None, Some(0), None, Some(1), Some(2), None, Some(3)];
        let p = Parents::new(vec![&g[..]; 7], &parents).unwrap();
        assert_eq!(p.lineages, vec![vec![0, 1, 3, 6], vec![2, 4], vec![5]]);
        assert!(Parents::new(vec![&g[..]; 2], &[None, Some(1)]).is_err());
        assert!(Parents::new(vec![&g[..]; 1], &[None, None]).is_err());
    }

    #[test]
    fn parents_are_drawn_by_lineage_at_the_share_and_never_before_a_grasp_is_kept() {
        let search = NeighbourSearch::default();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let none = Parents::default();
        assert!((0..100).all(|_| search.draw_parent(&none, &mut rng).is_none()));
        // One lineage of six grasps and one of a single grasp: the single one is drawn half the
        // time, not a seventh.
        let g = [0.0; 33];
        let parents = [None, Some(0), Some(1), Some(1), Some(0), Some(4), None];
        let p = Parents::new(vec![&g[..]; 7], &parents).unwrap();
        let n = 8000;
        let draws: Vec<Option<usize>> = (0..n).map(|_| search.draw_parent(&p, &mut rng)).collect();
        let drawn = draws.iter().flatten().count() as f64;
        assert!((drawn / n as f64 - search.share).abs() < 0.02, "{drawn}");
        let lone = draws.iter().flatten().filter(|&&i| i == 6).count() as f64;
        assert!((lone / drawn - 0.5).abs() < 0.03, "{}", lone / drawn);
    }
}
