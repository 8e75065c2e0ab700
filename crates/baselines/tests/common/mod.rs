//! Shared helpers: the built-in hand, seeded clouds, grasps and tiny datasets.
#![allow(dead_code)]

use model::data::RawObject;
use model::{GraspDataset, GraspNormaliser};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn hand() -> Arc<hand::HandModel> {
    static HAND: OnceLock<Arc<hand::HandModel>> = OnceLock::new();
    HAND.get_or_init(|| Arc::new(hand::HandModel::shadowhand().expect("built-in hand")))
        .clone()
}

pub fn joint_names() -> Vec<String> {
    hand().joint_names().iter().map(|s| s.to_string()).collect()
}

fn normal(r: &mut ChaCha8Rng) -> f64 {
    r.sample(rand_distr::StandardNormal)
}

/// `n` points of an anisotropic Gaussian blob about `centre` (metres).
pub fn cloud(r: &mut ChaCha8Rng, n: usize, centre: [f64; 3]) -> Vec<[f64; 3]> {
    (0..n)
        .map(|_| {
            [
                centre[0] + 0.05 * normal(r),
                centre[1] + 0.03 * normal(r),
                centre[2] + 0.02 * normal(r),
            ]
        })
        .collect()
}

/// A rotation matrix from a random quaternion.
pub fn rotation(r: &mut ChaCha8Rng) -> [[f64; 3]; 3] {
    baselines::frame::random_rotation(r)
}

/// A valid grasp: translation near `centre`, an orthonormal rotation, joints in the limits.
pub fn grasp(r: &mut ChaCha8Rng, centre: [f64; 3]) -> Vec<f64> {
    let h = hand();
    let l = h.limits();
    let mut g: Vec<f64> = (0..3).map(|a| centre[a] + 0.1 * normal(r)).collect();
    g.extend(hand::matrix_to_rot6d(&rotation(r)));
    g.extend(
        l.lower
            .iter()
            .zip(&l.upper)
            .map(|(lo, hi)| lo + (hi - lo) * r.random::<f64>()),
    );
    g
}

/// `objects` objects with `grasps` grasps each and clouds of `points`.
pub fn tiny_raw(seed: u64, objects: usize, grasps: usize, points: usize) -> Vec<RawObject> {
    let mut r = rng(seed);
    (0..objects)
        .map(|i| {
            let centre = [0.01 * i as f64, -0.02, 0.03];
            RawObject {
                name: format!("object{i}"),
                cloud: cloud(&mut r, points, centre),
                grasps: hand::GraspSet::from_rows(
                    24,
                    (0..grasps)
                        .map(|_| grasp(&mut r, centre))
                        .collect::<Vec<_>>(),
                )
                .expect("grasp rows"),
            }
        })
        .collect()
}

/// The dataset of [`tiny_raw`] with its fitted normaliser.
pub fn dataset(seed: u64, objects: usize, grasps: usize, points: usize) -> GraspDataset {
    let raw = tiny_raw(seed, objects, grasps, points);
    let norm = GraspDataset::fit_normaliser(&raw, hand().limits()).expect("normaliser");
    GraspDataset::new(&raw, norm).expect("dataset")
}

pub fn normaliser(scale: f64) -> GraspNormaliser {
    GraspNormaliser::new(scale, hand().limits()).expect("normaliser")
}

/// A fresh temporary directory for `name`.
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("baselines-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `R v`.
pub fn rotate(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    baselines::frame::rotate(r, v)
}
