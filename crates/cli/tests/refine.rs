//! `gagrasp refine` end to end on real GenDexGrasp apple grasps (needs ../shared), and its errors.

use std::path::{Path, PathBuf};
use std::process::Command;

fn gagrasp() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gagrasp"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gagrasp-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// The first `n` rows of the GenDexGrasp apple grasps as the project's JSON grasp file.
fn apple_grasps(shared: &std::path::Path, n: usize, out: &std::path::Path) {
    let csv = std::fs::read_to_string(
        shared.join("reference/gendexgrasp_apple_grasps/apple_final_q.csv"),
    )
    .expect("csv");
    let grasps: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .take(n)
        .map(|line| {
            line.split(',')
                .skip(3)
                .map(|v| v.parse().expect("number"))
                .collect()
        })
        .collect();
    let hand = hand::HandModel::shadowhand().expect("built-in hand");
    let file = serde_json::json!({
        "layout": "multidex33",
        "joint_names": hand.joint_names(),
        "grasps": grasps,
        "objects": vec!["contactdb+apple"; n],
    });
    std::fs::write(out, serde_json::to_vec(&file).expect("json")).expect("write grasps");
}

#[test]
fn refine_lowers_the_physics_loss_of_real_grasps() {
    let Some(shared) = geom::shared_data_dir() else {
        eprintln!("skipped: ../shared not found");
        return;
    };
    let dir = temp_dir("refine");
    let (input, output) = (dir.join("apple.json"), dir.join("refined.json"));
    apple_grasps(&shared, 3, &input);
    let mesh = shared.join("multidex/objects/contactdb/apple/apple.stl");
    let out = gagrasp()
        .args(["refine", "--iters", "20", "--grasps"])
        .arg(&input)
        .arg("--object")
        .arg(&mesh)
        .arg("--out")
        .arg(&output)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let row = stdout
        .lines()
        .find(|l| l.starts_with("mean L_phys"))
        .expect("loss row");
    let values: Vec<f64> = row
        .split_whitespace()
        .filter_map(|v| v.parse().ok())
        .collect();
    assert_eq!(values.len(), 2, "{row}");
    assert!(values[1] < values[0], "refinement lowers L_phys: {row}");
    let refined: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&output).expect("output")).expect("json");
    assert_eq!(refined["grasps"].as_array().map(Vec::len), Some(3));
    std::fs::remove_dir_all(&dir).ok();
}

/// `gagrasp refine` on inputs that do not exist, writing to `out`.
fn refine_missing_inputs(out: &Path) -> std::process::Output {
    gagrasp()
        .args([
            "refine",
            "--grasps",
            "/no/such/grasps.json",
            "--object",
            "/no/such/mesh.stl",
            "--out",
        ])
        .arg(out)
        .output()
        .expect("runs")
}

#[test]
fn refine_names_a_missing_grasp_file() {
    let dir = temp_dir("refine-missing");
    let out = refine_missing_inputs(&dir.join("out.json"));
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("/no/such/grasps.json"), "{stderr}");
    assert!(!dir.join("out.json").exists(), "nothing written");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn refine_refuses_an_output_it_cannot_write_before_the_work() {
    let dir = temp_dir("refine-out");
    let blocker = dir.join("a-file");
    std::fs::write(&blocker, b"x").expect("blocker");
    for (out, needle) in [
        (dir.join("refined.pt"), "give a .json path"),
        (blocker.join("refined.json"), "a-file"),
    ] {
        let run = refine_missing_inputs(&out);
        assert_eq!(run.status.code(), Some(1));
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(stderr.contains(needle), "{}: {stderr}", out.display());
        assert!(!out.exists());
    }
    std::fs::remove_dir_all(&dir).ok();
}
