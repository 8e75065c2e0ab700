//! The committed dataset (`data/synth`) agrees with itself and with the acceptance it states: the
//! manifest parses in this format, its fingerprint and rule are its configuration's, every grasp
//! on file passed clean `strict`, `isaac` and the perturbed runs, the counts add up to the totals
//! and to `grasps.json`, parents precede their children, an object listed as not holdable stopped
//! under the give-up yield, and every other object reached its target.

use std::collections::BTreeMap;
use std::path::Path;

use hand::io::GraspFile;
use synth::job::FORMAT_VERSION;
use synth::Manifest;

#[test]
fn the_committed_set_keeps_what_its_manifest_states() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/synth");
    let (manifest_path, grasps_path) = (dir.join("manifest.json"), dir.join("grasps.json"));
    if !manifest_path.is_file() || !grasps_path.is_file() {
        eprintln!("skipped: {} has no dataset", dir.display());
        return;
    }
    let text = std::fs::read_to_string(&manifest_path).unwrap();
    let m: Manifest = serde_json::from_str(&text).unwrap();
    assert_eq!(m.format, FORMAT_VERSION);
    assert_eq!(m.fingerprint, m.config.fingerprint());
    assert_eq!(m.acceptance_rule, m.config.acceptance.rule());

    let file = GraspFile::read(&grasps_path).unwrap();
    assert_eq!(file.grasps.len(), m.grasps.len());
    assert_eq!(m.totals.grasps, m.grasps.len());
    let clean_mm = sim::protocol::MAX_PENETRATION_MM;
    let mut kept: BTreeMap<&str, usize> = BTreeMap::new();
    for (k, (entry, object)) in m.grasps.iter().zip(&file.objects).enumerate() {
        assert_eq!(&entry.object, object, "grasp {k}");
        assert!(entry.strict_success && entry.strict_clean, "grasp {k}");
        let pen = entry.strict_penetration_mm.unwrap();
        assert!(pen <= clean_mm, "grasp {k}: {pen} mm inside");
        assert!(
            entry.isaac_displacement_m.is_some(),
            "grasp {k}: no isaac run"
        );
        assert!(
            entry.margin_worst_displacement_m.is_some(),
            "grasp {k}: no perturbed runs"
        );
        let index = kept.entry(&entry.object).or_default();
        if let Some(parent) = entry.parent {
            assert!(parent < *index, "grasp {k}: parent {parent} after it");
        }
        *index += 1;
    }

    let config = &m.config;
    let mut sums = [0usize; 5];
    for o in &m.objects {
        assert_eq!(
            o.kept,
            kept.get(o.name.as_str()).copied().unwrap_or(0),
            "{}",
            o.name
        );
        assert!(o.accepted <= o.strict_clean && o.strict_clean <= o.strict_passed);
        assert!(o.neighbour_accepted <= o.neighbour_attempts.min(o.accepted));
        let listed = m.not_holdable.iter().any(|n| n.name == o.name);
        assert_eq!(listed, o.not_holdable, "{}", o.name);
        if o.not_holdable {
            assert!(o.attempts >= config.give_up_attempts, "{}", o.name);
            let yield_ = o.accepted as f64 / o.attempts as f64;
            assert!(yield_ < config.give_up_yield, "{}: yield {yield_}", o.name);
        } else {
            assert!(
                o.complete && o.kept >= o.target,
                "{}: {} kept",
                o.name,
                o.kept
            );
        }
        for (s, v) in sums.iter_mut().zip([
            o.attempts,
            o.strict_passed,
            o.accepted,
            o.neighbour_attempts,
            o.kept,
        ]) {
            *s += v;
        }
    }
    let t = &m.totals;
    assert_eq!(
        sums,
        [
            t.attempts,
            t.strict_passed,
            t.accepted,
            t.neighbour_attempts,
            t.grasps
        ]
    );
    let cpu: f64 = m.objects.iter().map(|o| o.cpu_seconds).sum();
    assert!((cpu - t.cpu_seconds).abs() < 1e-6 * cpu.max(1.0));
    let per_grasp = t.cpu_seconds_per_grasp.unwrap();
    assert!((per_grasp - cpu / t.grasps as f64).abs() < 1e-9 * per_grasp);
}
