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

/// A scratch directory with the bad inputs of the battery below.
fn bad_inputs(tag: &str) -> std::path::PathBuf {
    let dir = scratch(tag);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let mut truncated = vec![0u8; 80];
    truncated.extend(10u32.to_le_bytes());
    truncated.extend(vec![0u8; 150]);
    std::fs::write(dir.join("truncated.stl"), truncated).expect("write");
    std::fs::write(
        dir.join("nan.obj"),
        "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .expect("write");
    std::fs::write(dir.join("empty.obj"), "# nothing\n").expect("write");
    let mut cube = String::new();
    for x in [0, 50] {
        for y in [0, 50] {
            for z in [0, 50] {
                cube += &format!("v {x} {y} {z}\n");
            }
        }
    }
    for f in [
        [1, 3, 2],
        [2, 3, 4],
        [5, 6, 7],
        [6, 8, 7],
        [1, 2, 5],
        [2, 6, 5],
        [3, 7, 4],
        [4, 7, 8],
        [1, 5, 3],
        [3, 5, 7],
        [2, 4, 6],
        [4, 8, 6],
    ] {
        cube += &format!("f {} {} {}\n", f[0], f[1], f[2]);
    }
    std::fs::write(dir.join("cube_mm.obj"), cube).expect("write");
    dir
}

const SHIPPED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../checkpoints/gagrasp");

#[test]
fn bad_meshes_are_refused_with_the_exact_reason() {
    let dir = bad_inputs("bad-meshes");
    let p = |f: &str| dir.join(f).display().to_string();
    let out = dir.join("never");
    let sample = |mesh: &str| {
        vec![
            "sample".to_string(),
            "--checkpoint".into(),
            SHIPPED.into(),
            "--object".into(),
            mesh.to_string(),
            "--n".into(),
            "2".into(),
            "--out".into(),
            out.display().to_string(),
        ]
    };
    let cases = [
        (
            p("truncated.stl"),
            format!(
                "{}: malformed STL file: binary header announces 10 triangles (584 bytes) but the file has 234 bytes (truncated or not an STL)",
                p("truncated.stl")
            ),
        ),
        (p("nan.obj"), format!("{}: vertex 1 is not finite: [NaN, 0.0, 0.0]", p("nan.obj"))),
        (p("empty.obj"), format!("{}: empty mesh (0 vertices, 0 triangles)", p("empty.obj"))),
        (
            p("cube_mm.obj"),
            format!(
                "{}: largest extent 50.000 m exceeds 10 m; the mesh is probably in millimetres (scale it by 0.001, e.g. with --scale 0.001)",
                p("cube_mm.obj")
            ),
        ),
    ];
    for (mesh, message) in &cases {
        let args = sample(mesh);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_fails_naming(&args, message, Some(&out));
    }
    let mut args = sample(&p("cube_mm.obj"));
    args.extend(["--scale".into(), "0.001".into()]);
    let ok = gagrasp().args(&args).output().expect("runs");
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert!(
        out.join("grasps.json").is_file(),
        "the millimetre cube is accepted with --scale 0.001"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_checkpoints_hands_and_outputs_are_refused() {
    let dir = bad_inputs("bad-others");
    let egg = dir.join("egg.stl");
    let egg_mesh = geom::primitives::ellipsoid_mesh([0.035, 0.03, 0.045], 24).expect("egg");
    geom::write_binary_stl(&egg, &egg_mesh).expect("egg written");
    let wrong = dir.join("wrong_shape");
    std::fs::create_dir_all(&wrong).expect("dir");
    std::fs::copy(
        format!("{SHIPPED}/model.safetensors"),
        wrong.join("model.safetensors"),
    )
    .expect("copy");
    let mut config: serde_json::Value =
        serde_json::from_slice(&std::fs::read(format!("{SHIPPED}/config.json")).expect("config"))
            .expect("json");
    let s = config["model"]["s_channels"].as_u64().expect("s_channels");
    config["model"]["s_channels"] = serde_json::json!(2 * s);
    std::fs::write(wrong.join("config.json"), config.to_string()).expect("write");
    let out = dir.join("never");
    let (egg_s, wrong_s, out_s) = (
        egg.display().to_string(),
        wrong.display().to_string(),
        out.display().to_string(),
    );
    let out = gagrasp()
        .args([
            "sample",
            "--checkpoint",
            &wrong_s,
            "--object",
            &egg_s,
            "--n",
            "2",
            "--out",
            &out_s,
        ])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!(
            "error: checkpoint {wrong_s}/model.safetensors: tensor "
        )) && stderr.contains("has shape [")
            && stderr.contains("], the model expects ["),
        "{stderr}"
    );
    let truncated = dir.join("truncated_ckpt");
    std::fs::create_dir_all(&truncated).expect("dir");
    std::fs::copy(
        format!("{SHIPPED}/config.json"),
        truncated.join("config.json"),
    )
    .expect("copy");
    let bytes = std::fs::read(format!("{SHIPPED}/model.safetensors")).expect("weights");
    std::fs::write(truncated.join("model.safetensors"), &bytes[..100]).expect("write");
    let t = truncated.display().to_string();
    assert_fails_naming(
        &[
            "sample",
            "--checkpoint",
            &t,
            "--object",
            &egg_s,
            "--n",
            "2",
            "--out",
            &out_s,
        ],
        &format!("error: checkpoint {t}/model.safetensors: corrupt safetensors"),
        Some(std::path::Path::new(&out_s)),
    );
    assert_fails_naming(
        &["eval", "--grasps", &egg_s, "--object", &egg_s, "--hand", "shadowhnad", "--protocol", "isaac"],
        "unknown hand name \"shadowhnad\": the built-in hands are shadowhand; otherwise give a URDF file",
        None,
    );
    let blocked = format!("{}/sub", dir.join("nan.obj").display());
    assert_fails_naming(
        &["demo", "--out", &blocked, "--n", "2"],
        &format!(
            "cannot create output directory {blocked}: {} is not an existing directory",
            dir.join("nan.obj").display()
        ),
        None,
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn demo_runs_on_the_builtin_object_and_writes_every_output() {
    let dir = scratch("demo");
    let out = gagrasp()
        .args(["demo", "--n", "2", "--seed", "1", "--out"])
        .arg(&dir)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("GAGrasp demo on builtin_egg: 2 grasps"),
        "{stdout}"
    );
    for f in [
        "builtin_egg.stl",
        "grasps.json",
        "grasps.npz",
        "grasps.pt",
        "eval_isaac.json",
        "eval_strict.json",
        "grasp.png",
        "viewer.html",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing; {stdout}");
    }
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("eval_isaac.json")).expect("report"))
            .expect("json");
    assert_eq!(report["n"], 2);
    let grasps = hand::io::GraspFile::read(dir.join("grasps.json")).expect("grasp file");
    assert_eq!(grasps.grasps.len(), 2);
    assert!(grasps.grasps.iter().flatten().all(|v| v.is_finite()));
    std::fs::remove_dir_all(&dir).ok();
}
