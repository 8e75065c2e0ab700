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

/// Runs the binary with `args`, asserts it fails with exit code 1 and a message containing
/// `needle`, and that nothing was created at `untouched` (when given).
fn assert_fails_naming(args: &[&str], needle: &str, untouched: Option<&std::path::Path>) {
    let out = gagrasp().args(args).output().expect("runs");
    assert_eq!(out.status.code(), Some(1), "{args:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(needle), "{args:?}: {stderr}");
    if let Some(path) = untouched {
        assert!(!path.exists(), "{args:?} wrote {}", path.display());
    }
}

fn scratch(tag: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("gagrasp-{tag}-{}", std::process::id()))
}

#[test]
fn unwritable_output_is_a_clear_error() {
    assert_fails_naming(
        &[
            "selftest",
            "--trials",
            "10",
            "--json",
            "/nonexistent-dir/report.json",
        ],
        "cannot write /nonexistent-dir/report.json: directory /nonexistent-dir does not exist",
        None,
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
    let dir = scratch("sample");
    let out = dir.to_string_lossy().to_string();
    let args = [
        "sample",
        "--checkpoint",
        "/no/such/checkpoint",
        "--object",
        "/no/such/mesh.stl",
        "--n",
        "2",
        "--out",
        &out,
    ];
    assert_fails_naming(&args, "/no/such/checkpoint", Some(&dir));
}

#[test]
fn train_names_a_missing_data_directory() {
    let dir = scratch("train");
    let out = dir.to_string_lossy().to_string();
    assert_fails_naming(
        &["train", "--data", "/no/such/data", "--out", &out],
        "/no/such/data",
        None,
    );
}

#[test]
fn eval_names_a_missing_grasp_file() {
    let args = [
        "eval",
        "--grasps",
        "/no/such/grasps.json",
        "--object",
        "/no/such/mesh.stl",
        "--protocol",
        "isaac",
    ];
    assert_fails_naming(&args, "/no/such/grasps.json", None);
}

#[test]
fn synth_names_a_missing_split_file() {
    let dir = scratch("synth");
    let out = dir.to_string_lossy().to_string();
    let args = [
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
        &out,
    ];
    assert_fails_naming(&args, "/no/such/", None);
}
