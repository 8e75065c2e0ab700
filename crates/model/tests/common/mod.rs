//! Shared helpers: seeded random clouds and grasps, the built-in hand, tiny datasets.
#![allow(dead_code)]

use model::data::RawObject;
use model::GraspNormaliser;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::{Arc, OnceLock};

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn hand() -> Arc<hand::HandModel> {
    static HAND: OnceLock<Arc<hand::HandModel>> = OnceLock::new();
    HAND.get_or_init(|| Arc::new(hand::HandModel::shadowhand().expect("built-in hand")))
        .clone()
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

/// A noisy grasp-like vector: translation near `centre`, two random (not orthonormal) columns,
/// joints uniform in the limits.
pub fn grasp(r: &mut ChaCha8Rng, centre: [f64; 3]) -> Vec<f64> {
    let h = hand();
    let l = h.limits();
    let mut g: Vec<f64> = (0..3).map(|a| centre[a] + 0.1 * normal(r)).collect();
    g.extend((0..6).map(|_| normal(r)));
    g.extend(
        l.lower
            .iter()
            .zip(&l.upper)
            .map(|(lo, hi)| lo + (hi - lo) * r.random::<f64>()),
    );
    g
}

/// A normaliser with scale `scale` and a reference point 0.3 m from the root (as fitted ones
/// have), so that tests run through the rotation-dependent translation map.
pub fn normaliser(scale: f64) -> GraspNormaliser {
    GraspNormaliser::new(scale, hand().limits())
        .and_then(|n| n.with_reference_offset([0.02, -0.01, 0.3]))
        .expect("normaliser")
}

/// A rotation matrix from a random quaternion.
pub fn rotation(r: &mut ChaCha8Rng) -> [[f64; 3]; 3] {
    let q: [f64; 4] = core::array::from_fn(|_| normal(r));
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    pga::embed::quaternion_to_matrix(q.map(|v| v / n))
}

/// `objects` objects with `grasps` valid grasps each (orthonormal rotations), clouds of `points`.
pub fn tiny_raw(seed: u64, objects: usize, grasps: usize, points: usize) -> Vec<RawObject> {
    let mut r = rng(seed);
    (0..objects)
        .map(|i| {
            let centre = [0.01 * i as f64, -0.02, 0.03];
            let cloud = cloud(&mut r, points, centre);
            let rows: Vec<Vec<f64>> = (0..grasps)
                .map(|_| {
                    let mut g = grasp(&mut r, centre);
                    let m = rotation(&mut r);
                    g[3..9].copy_from_slice(&hand::matrix_to_rot6d(&m));
                    g
                })
                .collect();
            let grasps = hand::GraspSet::from_rows(24, &rows).expect("grasp rows");
            RawObject {
                name: format!("object{i}"),
                cloud,
                grasps,
            }
        })
        .collect()
}

/// `|a - b| / |b|`.
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    assert!(den > 0.0);
    (num / den).sqrt()
}

/// Applies `u` to a grasp: the position as a point, the two columns as directions.
pub fn move_grasp(u: &pga::Versor<f64>, g: &[f64]) -> Vec<f64> {
    let mut out = g.to_vec();
    out[..3].copy_from_slice(&u.apply_point([g[0], g[1], g[2]]));
    out[3..6].copy_from_slice(&u.apply_direction([g[3], g[4], g[5]]));
    out[6..9].copy_from_slice(&u.apply_direction([g[6], g[7], g[8]]));
    out
}

/// [`tiny_raw`]'s objects (seed 1, 64-point clouds) as a dataset with its fitted normaliser.
pub fn tiny_dataset(objects: usize, grasps: usize) -> model::GraspDataset {
    let raw = tiny_raw(1, objects, grasps, 64);
    let norm = model::GraspDataset::fit_normaliser(&raw, hand().limits()).unwrap();
    model::GraspDataset::new(&raw, norm).unwrap()
}

/// A training configuration for tiny runs: seed 9, batches of 2 objects x 4 grasps, a
/// checkpoint every 2 updates.
pub fn tiny_train_config(steps: usize) -> model::TrainConfig {
    let mut c = model::TrainConfig::new(9, steps);
    c.objects_per_batch = 2;
    c.grasps_per_object = 4;
    c.checkpoint_every = 2;
    c
}
