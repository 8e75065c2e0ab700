//! `gagrasp export-mjcf` end to end: the scene of a GenDexGrasp apple grasp loads in MuJoCo's
//! Python package (`MjModel.from_xml_path`), its keyframe applies and it steps without error;
//! a bad index writes nothing; a build without MuJoCo refuses `--engine mujoco` (`eval`,
//! `synth`). Needs ../shared (skips without it); the MuJoCo check needs the Python that
//! `scripts/mujoco-env.sh` prints as GAGRASP_MUJOCO_PYTHON (skips without it).

use std::process::Command;

fn gagrasp() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gagrasp"))
}

/// Loads the scene, applies the keyframe "grasp", checks its size, steps it 60 times.
const CHECK: &str = r#"
import sys, mujoco, numpy as np
m = mujoco.MjModel.from_xml_path(sys.argv[1])
d = mujoco.MjData(m)
key = m.key("grasp").id
mujoco.mj_resetDataKeyframe(m, d, key)
assert np.allclose(d.qpos, m.key_qpos[key]), "keyframe not applied"
assert (m.nq, m.nv, m.nu) == (29, 28, 22), (m.nq, m.nv, m.nu)
assert np.allclose(d.ctrl, m.key_ctrl[key])
mujoco.mj_forward(m, d)
touching = d.ncon
for _ in range(60):
    mujoco.mj_step(m, d)
assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel)), "diverged"
print(f"nq {m.nq} nu {m.nu} contacts {touching} moved {np.linalg.norm(d.qpos[:3]):.4f} m")
"#;

#[test]
fn an_exported_scene_loads_steps_in_mujoco_and_bad_indices_write_nothing() {
    let Some(shared) = geom::shared_data_dir() else {
        eprintln!("skipped: ../shared not found");
        return;
    };
    let grasps = shared.join("reference/gendexgrasp_apple_grasps/apple_final_q.npy");
    let mesh = shared.join("multidex/objects/contactdb/apple/apple.stl");
    let dir = std::env::temp_dir().join(format!("gagrasp-export-{}", std::process::id()));
    let out = dir.join("scene");
    std::fs::create_dir_all(&dir).expect("temp dir");
    let run = |index: &str| {
        gagrasp()
            .args(["export-mjcf", "--grasps"])
            .arg(&grasps)
            .arg("--object")
            .arg(&mesh)
            .args(["--index", index, "--out"])
            .arg(&out)
            .output()
            .expect("runs")
    };
    let bad = run("100000");
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--index 100000"));
    assert!(!out.exists(), "a bad index wrote {}", out.display());
    let good = run("3");
    assert!(
        good.status.success(),
        "{}",
        String::from_utf8_lossy(&good.stderr)
    );
    let scene = out.join("scene.xml");
    let xml = std::fs::read_to_string(&scene).expect("scene written");
    assert!(xml.contains("<key name=\"grasp\""), "{xml}");
    match std::env::var_os("GAGRASP_MUJOCO_PYTHON") {
        None => eprintln!(
            "skipped the MuJoCo load: GAGRASP_MUJOCO_PYTHON is not set (scripts/mujoco-env.sh)"
        ),
        Some(python) => {
            let check = Command::new(python)
                .args(["-c", CHECK])
                .arg(&scene)
                .output()
                .expect("python runs");
            assert!(
                check.status.success(),
                "{}{}",
                String::from_utf8_lossy(&check.stdout),
                String::from_utf8_lossy(&check.stderr)
            );
            println!("{}", String::from_utf8_lossy(&check.stdout));
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A build without the `mujoco` feature refuses `--engine mujoco` before reading anything, and
/// says how to get it.
#[cfg(not(feature = "mujoco"))]
#[test]
fn eval_on_mujoco_without_the_feature_says_how_to_build_it() {
    let out = gagrasp()
        .args([
            "eval",
            "--grasps",
            "missing.json",
            "--object",
            "missing.stl",
            "--protocol",
            "isaac",
            "--engine",
            "mujoco",
        ])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--features mujoco"), "{stderr}");
}

/// `synth --engine rapier,mujoco` without the feature is refused before anything is written.
#[cfg(not(feature = "mujoco"))]
#[test]
fn synth_accepting_on_mujoco_without_the_feature_writes_nothing() {
    let out_dir = std::env::temp_dir().join(format!("gagrasp_synth_mj_{}", std::process::id()));
    let out = gagrasp()
        .args([
            "synth",
            "--objects",
            "missing",
            "--split",
            "missing.json",
            "--per-object",
            "1",
            "--engine",
            "rapier,mujoco",
            "--out",
        ])
        .arg(&out_dir)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--features mujoco"), "{stderr}");
    assert!(!out_dir.exists(), "{} written", out_dir.display());
}
