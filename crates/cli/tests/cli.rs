//! The binary as a user runs it: exit codes, messages, files written.

use std::process::Command;

fn gagrasp() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gagrasp"))
}

#[test]
fn help_lists_the_subcommands() {
    let out = gagrasp().arg("--help").output().expect("runs");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("selftest"), "{text}");
}

#[test]
fn selftest_passes_and_writes_json() {
    let dir = std::env::temp_dir().join(format!("gagrasp-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let json = dir.join("selftest.json");
    let out = gagrasp()
        .args(["selftest", "--trials", "200", "--seed", "3", "--json"])
        .arg(&json)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("7 passed, 0 failed"), "{stdout}");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json).expect("json written")).expect("valid JSON");
    assert_eq!(report["checks"].as_array().map(Vec::len), Some(7));
    assert!(std::fs::read_dir(&dir).expect("dir").all(|e| !e
        .expect("entry")
        .file_name()
        .to_string_lossy()
        .ends_with(".tmp")));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unwritable_output_is_a_clear_error() {
    let out = gagrasp()
        .args([
            "selftest",
            "--trials",
            "10",
            "--json",
            "/nonexistent-dir/report.json",
        ])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(
            "cannot write /nonexistent-dir/report.json: directory /nonexistent-dir does not exist"
        ),
        "{stderr}"
    );
}

#[test]
fn unknown_subcommand_is_refused() {
    let out = gagrasp().arg("frobnicate").output().expect("runs");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unrecognized subcommand"));
}

#[test]
fn sample_names_a_missing_checkpoint() {
    let dir = std::env::temp_dir().join(format!("gagrasp-sample-{}", std::process::id()));
    let out = gagrasp()
        .args([
            "sample",
            "--checkpoint",
            "/no/such/checkpoint",
            "--object",
            "/no/such/mesh.stl",
            "--n",
            "2",
            "--out",
        ])
        .arg(&dir)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("/no/such/checkpoint"), "{stderr}");
    assert!(!dir.exists(), "nothing written");
}

#[test]
fn train_names_a_missing_data_directory() {
    let dir = std::env::temp_dir().join(format!("gagrasp-train-{}", std::process::id()));
    let out = gagrasp()
        .args(["train", "--data", "/no/such/data", "--out"])
        .arg(&dir)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("/no/such/data"), "{stderr}");
}

#[test]
fn eval_names_a_missing_grasp_file() {
    let out = gagrasp()
        .args([
            "eval",
            "--grasps",
            "/no/such/grasps.json",
            "--object",
            "/no/such/mesh.stl",
            "--protocol",
            "isaac",
        ])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("/no/such/grasps.json"), "{stderr}");
}

#[test]
fn synth_names_a_missing_split_file() {
    let dir = std::env::temp_dir().join(format!("gagrasp-synth-{}", std::process::id()));
    let out = gagrasp()
        .args([
            "synth",
            "--objects",
            "/no/such/objects",
            "--split",
            "/no/such/split.json",
            "--per-object",
            "1",
            "--seed",
            "0",
            "--out",
        ])
        .arg(&dir)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("/no/such/"), "{stderr}");
}
