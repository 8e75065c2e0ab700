//! What the examples share: the shared data folder and the grasp count from the command line, and
//! the project's training grasps of one object.

// Each example uses part of this.
#![allow(dead_code)]

use hand::HandModel;

/// `../shared/data` and the first argument as a grasp count (`default` when absent); `None` (after
/// saying so) when the shared data is missing.
pub fn data_and_count(
    default: usize,
) -> Result<Option<(std::path::PathBuf, usize)>, Box<dyn std::error::Error>> {
    let Some(data) = geom::shared_data_dir() else {
        println!("skipped: ../shared/data not found");
        return Ok(None);
    };
    let n: usize = std::env::args()
        .nth(1)
        .map_or(Ok(default), |s| s.parse())
        .map_err(|e| format!("N: {e}"))?;
    Ok(Some((data, n)))
}

/// The first `n` grasps of `object` in the project's training set (`data/synth/grasps.json`).
pub fn training_grasps(
    hand: &HandModel,
    object: &str,
    n: usize,
) -> Result<Vec<Vec<f64>>, Box<dyn std::error::Error>> {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/synth/grasps.json");
    let set = sim::grasp_input::read_grasps(&path, hand)?;
    Ok(set
        .grasps
        .into_iter()
        .zip(set.objects)
        .filter(|(_, o)| o.as_deref() == Some(object))
        .map(|(g, _)| g)
        .take(n)
        .collect())
}
