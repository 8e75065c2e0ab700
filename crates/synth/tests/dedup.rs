//! Near-duplicates are removed, distinct grasps kept; split and shard inputs are checked.

use synth::pipeline::{load_synth_hand, parse_shard, read_split};
use synth::{dedup, DedupThresholds, SynthError};

#[test]
fn dedup_drops_only_near_duplicates() {
    if geom::shared_data_dir().is_none() {
        println!("skipped: no shared data");
        return;
    }
    let hand = load_synth_hand(None).unwrap();
    let mut a = vec![0.0; 33];
    a[3] = 1.0;
    a[7] = 1.0;
    let mut near = a.clone();
    near[0] += 0.002;
    near[12] += 0.05;
    let mut far_t = a.clone();
    far_t[1] += 0.05;
    let mut far_q = a.clone();
    for v in &mut far_q[9..] {
        *v += 0.2;
    }
    let mut far_r = a.clone();
    far_r[4] = 0.5;
    let grasps: Vec<&[f64]> = vec![&a, &near, &far_t, &far_q, &far_r, &a];
    assert_eq!(
        dedup(&hand.model, &grasps, &DedupThresholds::default()),
        vec![0, 2, 3, 4]
    );
}

#[test]
fn bad_split_and_shard_are_typed_errors() {
    let dir = std::env::temp_dir().join(format!("synth_split_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let missing = dir.join("none.json");
    assert!(matches!(
        read_split(&missing),
        Err(SynthError::Split { .. })
    ));
    let bad = dir.join("bad.json");
    std::fs::write(&bad, r#"{"train": ["a", 3], "test": []}"#).unwrap();
    let e = read_split(&bad).unwrap_err().to_string();
    assert!(e.contains("bad.json") && e.contains("train"), "{e}");
    let twice = dir.join("twice.json");
    std::fs::write(&twice, r#"{"train": ["a"], "validate": ["a"]}"#).unwrap();
    assert!(read_split(&twice)
        .unwrap_err()
        .to_string()
        .contains("twice"));
    let ok = dir.join("ok.json");
    std::fs::write(&ok, r#"{"train": ["x+a"], "validate": ["x+b"]}"#).unwrap();
    assert_eq!(
        read_split(&ok).unwrap(),
        vec![
            ("x+a".into(), "train".into()),
            ("x+b".into(), "test".into())
        ]
    );
    assert_eq!(parse_shard("1/3").unwrap(), (1, 3));
    for s in ["3/3", "a/2", "1", "0/0"] {
        assert!(parse_shard(s).is_err(), "{s}");
    }
}
