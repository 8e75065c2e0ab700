//! Set metrics of the anchors: success rate and joint diversity.

/// Mean over joint coordinates of the per-joint standard deviation (radians) of `grasps` (each the
/// joint vector only). Population deviation (divide by N). `None` with fewer than two grasps.
pub fn diversity(joints: &[&[f64]]) -> Option<f64> {
    let n = joints.len();
    let dof = joints.first()?.len();
    if n < 2 || dof == 0 {
        return None;
    }
    let mut total = 0.0;
    for j in 0..dof {
        let mean = joints.iter().map(|q| q[j]).sum::<f64>() / n as f64;
        let var = joints.iter().map(|q| (q[j] - mean).powi(2)).sum::<f64>() / n as f64;
        total += var.sqrt();
    }
    Some(total / dof as f64)
}

/// The arithmetic mean, `None` when empty.
pub fn mean(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values
        .into_iter()
        .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}
