//! Inputs for the `gagrasp view` tests: a box object, grasps around it, an evaluation report.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh scratch directory for one test.
pub fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gagrasp-view-{tag}-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Runs the binary.
pub fn gagrasp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gagrasp"))
        .args(args)
        .output()
        .expect("runs")
}

/// `path` as a string argument.
pub fn arg(path: &Path) -> String {
    path.to_string_lossy().into_owned()
}

/// Writes a 6 x 4 x 8 cm box as binary STL.
pub fn write_object(dir: &Path) -> PathBuf {
    let path = dir.join("box.stl");
    let mesh = geom::primitives::box_mesh([0.03, 0.02, 0.04]).expect("box");
    geom::write_binary_stl(&path, &mesh).expect("stl");
    path
}

/// `n` grasps of the built-in hand: palms facing the box from around it, joints at mid-range.
pub fn grasps(n: usize) -> Vec<Vec<f64>> {
    let hand = hand::HandModel::shadowhand().expect("hand");
    (0..n)
        .map(|i| {
            let a = 0.9 * i as f64;
            // rotate the hand's +z (forearm → fingers) to point at the box from direction a
            let dir = [a.cos(), a.sin(), 0.0];
            let z = [-dir[0], -dir[1], 0.0];
            let x = [0.0, 0.0, 1.0];
            let y = [
                z[1] * x[2] - z[2] * x[1],
                z[2] * x[0] - z[0] * x[2],
                z[0] * x[1] - z[1] * x[0],
            ];
            let r = [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]];
            let mut g: Vec<f64> = dir.iter().map(|d| d * 0.36).collect();
            g.extend(hand::matrix_to_rot6d(&r));
            g.extend(hand.limits().midpoint());
            g
        })
        .collect()
}

/// Writes `grasps` as the project's JSON grasp file, every grasp of object `name`.
pub fn write_grasps(dir: &Path, grasps: Vec<Vec<f64>>, name: &str) -> PathBuf {
    let hand = hand::HandModel::shadowhand().expect("hand");
    let path = dir.join("grasps.json");
    let objects = vec![name.to_string(); grasps.len()];
    let set = hand::GraspSet::from_rows(hand.dof(), &grasps).expect("grasp rows");
    hand::io::GraspFile::new(&hand, &set, objects)
        .write(&path)
        .expect("grasp file");
    path
}

/// Writes an evaluation report for `n` grasps: even ones succeed, odd ones fail, the last has an error.
pub fn write_report(dir: &Path, n: usize) -> PathBuf {
    let rows: Vec<serde_json::Value> = (0..n)
        .map(|i| {
            if i + 1 == n {
                serde_json::json!({"object": "box", "index": i, "success": false,
                    "penetration_mm": null, "contacts": 0, "error": "grasp 3: joints far outside the limits"})
            } else {
                serde_json::json!({"object": "box", "index": i, "success": i % 2 == 0,
                    "penetration_mm": 0.5 + i as f64, "contacts": 3 + i})
            }
        })
        .collect();
    let path = dir.join("eval.json");
    let report = serde_json::json!({"protocol": "isaac", "steps": 60, "n": n, "per_grasp": rows});
    std::fs::write(&path, report.to_string()).expect("report");
    path
}

/// Pixels of `img` that are a shade `k · rgb` (k in [0.25, 1.02]) of `rgb`, within `tolerance`.
pub fn shades_of(img: &viz::Image, rgb: [u8; 3], tolerance: f64) -> usize {
    let b = rgb.map(f64::from);
    let bb: f64 = b.iter().map(|x| x * x).sum();
    img.pixels()
        .iter()
        .filter(|p| {
            let q = [p[0], p[1], p[2]].map(f64::from);
            let k = (q[0] * b[0] + q[1] * b[1] + q[2] * b[2]) / bb;
            let r: f64 = (0..3)
                .map(|i| (q[i] - k * b[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            (0.25..=1.02).contains(&k) && r < tolerance
        })
        .count()
}
