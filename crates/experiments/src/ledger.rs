//! The score ledger: every score an experiment computes, one JSON file per entry in a directory
//! committed beside the reports (`docs/results/scores/` by default). A fresh clone rebuilds any
//! report from its entries without training or sampling again, and a model trained once is paid
//! for once, however many later runs use its score.
//!
//! An entry is found by its key: the model's name, the [`ModelIdentity`] of its weights, the
//! objects and the scoring. Each entry also records the fingerprint of the weights it was scored
//! with. When those weights are present and their fingerprint differs, the entry is stale (the
//! trainer changed without a new [`crate::models::TRAINING_REVISION`], or another machine rounded
//! differently) and the score is computed again.

use crate::error::{ExperimentError, Result};
use crate::score::Score;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What determines a model's weights.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ModelIdentity {
    /// A model an experiment trains: training is deterministic, so its recipe (model, fraction,
    /// updates, seed, settings, training revision, the training data's fingerprint) determines
    /// its weights, and its entries stay usable once the weights are gone.
    Recipe(String),
    /// A model loaded from a file (the shipped checkpoint, the control's grasp file): the
    /// fingerprint of the file's bytes.
    File(String),
}

impl ModelIdentity {
    fn key(&self) -> String {
        match self {
            ModelIdentity::Recipe(r) => format!("recipe {r}"),
            ModelIdentity::File(f) => format!("file {f}"),
        }
    }
}

/// The fingerprint of a file's bytes (FNV-1a, hex).
pub fn fingerprint(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path)
        .map_err(|e| ExperimentError::Input(format!("cannot read {}: {e}", path.display())))?;
    Ok(format!("{:016x}", model::data::bytes_hash(&bytes)))
}

/// One ledger entry.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Entry {
    key: String,
    /// Fingerprint of the weights file the score was computed with.
    weights: Option<String>,
    score: Score,
}

/// The ledger directory.
#[derive(Debug, Clone)]
pub struct Ledger {
    pub dir: PathBuf,
}

/// The key of the score of `model` (with `identity`) on `objects` under `scoring_key`, by the
/// evaluator of [`sim::protocol::EVALUATOR_REVISION`] (a score from an earlier evaluator is not
/// reused).
pub fn score_key(
    model: &str,
    identity: &ModelIdentity,
    objects: &[&str],
    scoring_key: &str,
) -> String {
    format!(
        "{model}|{}|{objects:?}|{scoring_key}|evaluator {}",
        identity.key(),
        sim::protocol::EVALUATOR_REVISION
    )
}

impl Ledger {
    fn path(&self, key: &str) -> PathBuf {
        self.dir
            .join(format!("{:016x}.json", model::data::name_hash(key)))
    }

    /// The score kept under `key`, unless it was computed with other weights than `weights`
    /// (the fingerprint of the weights present now; `None`: none present, which trusts the
    /// entry). An unreadable entry, or one whose key differs (a hash collision), counts as
    /// absent and is replaced by the next [`Ledger::put`].
    pub fn get(&self, key: &str, weights: Option<&str>) -> Option<Score> {
        let bytes = std::fs::read(self.path(key)).ok()?;
        let entry: Entry = serde_json::from_slice(&bytes).ok()?;
        let same_weights = match (weights, entry.weights.as_deref()) {
            (Some(now), Some(then)) => now == then,
            _ => true,
        };
        (entry.key == key && same_weights).then_some(entry.score)
    }

    /// Keeps `score` under `key`, with the fingerprint of the weights it was computed with
    /// (written atomically).
    pub fn put(&self, key: &str, weights: Option<String>, score: &Score) -> Result<()> {
        std::fs::create_dir_all(&self.dir).map_err(|e| {
            ExperimentError::Input(format!("cannot create {}: {e}", self.dir.display()))
        })?;
        let entry = Entry {
            key: key.to_string(),
            weights,
            score: score.clone(),
        };
        let json =
            serde_json::to_vec_pretty(&entry).map_err(|e| ExperimentError::Input(e.to_string()))?;
        geom::write_atomic(&self.path(key), &json)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn score(isaac: f64) -> Score {
        serde_json::from_value(serde_json::json!({
            "model": "m",
            "per_object": [{"object": "a", "diagonal_m": 0.1, "n": 4, "isaac": isaac, "strict": 0.25,
                "isaac_clean": isaac, "strict_clean": 0.25, "diversity_rad": 0.1,
                "sample_seconds": 1.0}],
        }))
        .unwrap()
    }

    fn ledger(name: &str) -> Ledger {
        let dir =
            std::env::temp_dir().join(format!("gagrasp-ledger-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        Ledger { dir }
    }

    #[test]
    fn an_entry_is_found_by_its_key_and_checked_against_present_weights() {
        let l = ledger("key");
        let recipe = ModelIdentity::Recipe("m-f0.5-s10-seed0".into());
        let key = score_key("m", &recipe, &["a"], "Scoring {}");
        assert!(l.get(&key, None).is_none());
        l.put(&key, Some("w1".into()), &score(0.5)).unwrap();
        assert_eq!(l.get(&key, None), Some(score(0.5)), "weights gone: trusted");
        assert_eq!(l.get(&key, Some("w1")), Some(score(0.5)));
        assert!(l.get(&key, Some("w2")).is_none(), "other weights: stale");
        let other = score_key("m", &recipe, &["b"], "Scoring {}");
        assert!(l.get(&other, None).is_none(), "other objects");
        let file = score_key("m", &ModelIdentity::File("w1".into()), &["a"], "Scoring {}");
        assert_ne!(file, key);
        l.put(&key, Some("w2".into()), &score(0.75)).unwrap();
        assert_eq!(l.get(&key, Some("w2")), Some(score(0.75)), "replaced");
        let _ = std::fs::remove_dir_all(&l.dir);
    }

    #[test]
    fn a_corrupt_entry_counts_as_absent() {
        let l = ledger("corrupt");
        let key = score_key("m", &ModelIdentity::File("f".into()), &["a"], "s");
        l.put(&key, None, &score(0.5)).unwrap();
        std::fs::write(l.path(&key), b"{\"key\": ").unwrap();
        assert!(l.get(&key, None).is_none());
        l.put(&key, None, &score(0.25)).unwrap();
        assert_eq!(l.get(&key, None), Some(score(0.25)));
        let _ = std::fs::remove_dir_all(&l.dir);
    }
}
