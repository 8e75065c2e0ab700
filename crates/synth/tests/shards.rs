//! A run split into shards and merged writes the same dataset as the run in one piece: `grasps.json`
//! and `shadowhand.pt` byte for byte, and the manifest equal but for the timings and the command
//! line. A second run into a directory that a live run holds is refused.

use std::path::{Path, PathBuf};

use geom::shared_data_dir;
use synth::pipeline::{run_synth, DatasetRun, SYNTH_LOCK};

const OBJECTS: [&str; 2] = ["contactdb+cube_small", "contactdb+cylinder_small"];

fn run(objects: &Path, split: &Path, out: &Path, edit: impl FnOnce(&mut DatasetRun)) {
    let mut args = DatasetRun::new(objects, split, 1, out);
    args.steps = 60;
    args.chunk_size = 4;
    args.cache_dir = Some(out.parent().unwrap().join("cache"));
    edit(&mut args);
    run_synth(&args, &sim::Quiet).unwrap();
}

/// The manifest without what legitimately differs: timings and the command line.
fn comparable_manifest(dir: &Path) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(map) => {
                for key in [
                    "command",
                    "cpu_seconds",
                    "wall_seconds",
                    "accepted_per_cpu_hour",
                    "cpu_seconds_per_grasp",
                ] {
                    map.remove(key);
                }
                map.values_mut().for_each(strip);
            }
            serde_json::Value::Array(items) => items.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let text = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    strip(&mut v);
    v
}

fn copy_chunks(from: &Path, to: &Path) {
    for object in std::fs::read_dir(from.join("chunks")).unwrap() {
        let object = object.unwrap().path();
        let target: PathBuf = to.join("chunks").join(object.file_name().unwrap());
        std::fs::create_dir_all(&target).unwrap();
        for chunk in std::fs::read_dir(&object).unwrap() {
            let chunk = chunk.unwrap().path();
            std::fs::copy(&chunk, target.join(chunk.file_name().unwrap())).unwrap();
        }
    }
}

#[test]
fn sharded_and_merged_equals_one_run() {
    let Some(data) = shared_data_dir() else {
        println!("skipped: no shared data");
        return;
    };
    let objects = data.join("multidex/objects");
    let root = std::env::temp_dir().join(format!("synth_shards_{}", std::process::id()));
    std::fs::create_dir_all(&root).unwrap();
    let split = root.join("split.json");
    std::fs::write(
        &split,
        serde_json::json!({"train": [OBJECTS[0]], "test": [OBJECTS[1]]}).to_string(),
    )
    .unwrap();
    let whole = root.join("whole");
    run(&objects, &split, &whole, |_| {});
    let merged = root.join("merged");
    for i in 0..2 {
        let shard = root.join(format!("shard{i}"));
        run(&objects, &split, &shard, |a| {
            a.shard = Some(format!("{i}/2"))
        });
        copy_chunks(&shard, &merged);
    }
    run(&objects, &split, &merged, |a| a.merge_only = true);
    for file in ["grasps.json", "shadowhand.pt"] {
        let (a, b) = (
            std::fs::read(whole.join(file)).unwrap(),
            std::fs::read(merged.join(file)).unwrap(),
        );
        assert!(
            a == b,
            "{file} differs between the whole and the merged run"
        );
    }
    assert_eq!(comparable_manifest(&whole), comparable_manifest(&merged));
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn a_second_writer_is_refused() {
    let Some(data) = shared_data_dir() else {
        println!("skipped: no shared data");
        return;
    };
    let root = std::env::temp_dir().join(format!("synth_lock_{}", std::process::id()));
    let out = root.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // a live process (this one) holds the directory
    std::fs::write(out.join(SYNTH_LOCK), std::process::id().to_string()).unwrap();
    let split = root.join("split.json");
    std::fs::write(
        &split,
        serde_json::json!({"train": [OBJECTS[0]], "test": []}).to_string(),
    )
    .unwrap();
    let args = DatasetRun::new(data.join("multidex/objects"), &split, 1, &out);
    let err = run_synth(&args, &sim::Quiet).unwrap_err().to_string();
    assert!(
        err.contains("in use by another synthesis run") && err.contains(&out.display().to_string()),
        "{err}"
    );
    assert!(!out.join("chunks").exists(), "nothing was written");
    std::fs::remove_dir_all(&root).ok();
}
