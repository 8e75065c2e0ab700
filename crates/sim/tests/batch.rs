//! Batches: bad grasps and bad meshes become per-grasp errors while the rest is evaluated, and
//! results are bit-identical whatever the thread count.

mod common;

use std::path::PathBuf;

use hand::HandModel;
use sim::cli::{run_eval, EvalArgs};
use sim::protocol::Protocol;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sim-test-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The pinch and three perturbations of it, then the bad rows.
fn batch(hand: &HandModel) -> (Vec<serde_json::Value>, geom::Mesh) {
    let (grasp, object) = common::pinch(hand, common::GAP);
    let mut rows: Vec<serde_json::Value> = Vec::new();
    for k in 0..4 {
        let mut g = grasp.clone();
        g[0] += 0.001 * k as f64;
        rows.push(serde_json::json!(g));
    }
    let mut nan: Vec<serde_json::Value> = grasp.iter().map(|v| serde_json::json!(v)).collect();
    nan[12] = serde_json::Value::Null;
    rows.push(serde_json::Value::Array(nan));
    rows.push(serde_json::json!(grasp[..30].to_vec()));
    let mut far = grasp.clone();
    far[9 + 3] = 3.0;
    rows.push(serde_json::json!(far));
    (rows, object.mesh().clone())
}

fn write_inputs(
    dir: &std::path::Path,
    rows: &[serde_json::Value],
    objects: Option<Vec<&str>>,
) -> PathBuf {
    let mut file = serde_json::json!({"layout": "multidex33", "grasps": rows});
    if let Some(o) = objects {
        file["objects"] = serde_json::json!(o);
    }
    let path = dir.join("grasps.json");
    std::fs::write(&path, serde_json::to_vec(&file).unwrap()).unwrap();
    path
}

#[test]
fn bad_grasps_are_reported_and_the_rest_evaluated() {
    let hand = HandModel::shadowhand().unwrap();
    let (rows, mesh) = batch(&hand);
    let dir = temp_dir("bad");
    let mesh_path = dir.join("box.stl");
    geom::write_binary_stl(&mesh_path, &mesh).unwrap();
    let grasps = write_inputs(&dir, &rows, None);
    let mut args = EvalArgs::new(&grasps, Protocol::Isaac);
    args.object = Some(mesh_path);
    let report = run_eval(&args).unwrap();
    assert_eq!(report.n, 7);
    assert_eq!(report.errors, 3);
    for r in &report.per_grasp[..4] {
        assert!(r.error.is_none(), "{:?}", r.error);
        assert!((1..=6).contains(&r.pushes_run), "{}", r.pushes_run);
        assert!(r.displacement_m[..r.pushes_run]
            .iter()
            .all(|d| d.is_finite()));
    }
    let e = |i: usize| report.per_grasp[i].error.clone().unwrap();
    assert!(
        e(4).contains("grasp 4") && e(4).contains("not finite"),
        "{}",
        e(4)
    );
    assert!(e(5).contains("30 floats, expected 33"), "{}", e(5));
    assert!(
        e(6).contains("FFJ3") && e(6).contains("outside its limits"),
        "{}",
        e(6)
    );
    assert!(report.per_grasp[..4].iter().any(|r| r.success));
    let json: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
    assert_eq!(json["protocol"], "isaac");
    assert_eq!(
        json["per_grasp"][0]["displacement_m"]
            .as_array()
            .unwrap()
            .len(),
        6
    );
    assert!(report.table().contains("overall"));
}

#[test]
fn a_mesh_that_fails_decomposition_fails_only_its_grasps() {
    let hand = HandModel::shadowhand().unwrap();
    let (rows, mesh) = batch(&hand);
    let dir = temp_dir("flat");
    let objects = dir.join("objects");
    let good = objects.join("test").join("box").join("box.stl");
    let flat = objects.join("test").join("flat").join("flat.stl");
    std::fs::create_dir_all(good.parent().unwrap()).unwrap();
    std::fs::create_dir_all(flat.parent().unwrap()).unwrap();
    geom::write_binary_stl(&good, &mesh).unwrap();
    let sheet = geom::Mesh::new(
        "flat",
        vec![
            [0.0, 0.0, 0.0],
            [0.05, 0.0, 0.0],
            [0.05, 0.05, 0.0],
            [0.0, 0.05, 0.0],
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    )
    .unwrap();
    geom::write_binary_stl(&flat, &sheet).unwrap();
    let names = vec!["test+box", "test+flat", "test+box", "test+missing"];
    let grasps = write_inputs(&dir, &rows[..4], Some(names));
    let mut args = EvalArgs::new(&grasps, Protocol::Isaac);
    args.objects = Some(objects);
    let report = run_eval(&args).unwrap();
    assert_eq!(report.n, 4);
    assert!(report.per_grasp[0].error.is_none());
    assert!(report.per_grasp[2].error.is_none());
    let flat_error = report.per_grasp[1].error.clone().unwrap();
    assert!(
        flat_error.contains("convex decomposition failed"),
        "{flat_error}"
    );
    let missing = report.per_grasp[3].error.clone().unwrap();
    assert!(missing.contains("missing.stl"), "{missing}");
    assert_eq!(report.input_errors.len(), 2);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let hand = HandModel::shadowhand().unwrap();
    let (grasp, object) = common::pinch(&hand, common::GAP);
    let grasps: Vec<Vec<f64>> = (0..6)
        .map(|k| {
            let mut g = grasp.clone();
            g[1] += 0.0015 * k as f64;
            g
        })
        .collect();
    let ev = sim::Evaluator::new(Protocol::Strict, 20, hand).unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| ev.evaluate(&object, &grasps, 0))
    };
    let (one, two, three) = (run(1), run(2), run(3));
    let bits = |r: &Vec<sim::GraspReport>| -> Vec<u64> {
        r.iter()
            .flat_map(|g| {
                g.displacement_m
                    .iter()
                    .chain(&g.rotation_deg)
                    .map(|v| v.to_bits())
            })
            .collect()
    };
    assert_eq!(bits(&one), bits(&two));
    assert_eq!(bits(&one), bits(&three));
    // the rest field by field (NaN for skipped pushes makes the rows unequal under `==`)
    let rest = |r: &Vec<sim::GraspReport>| -> Vec<_> {
        r.iter()
            .map(|g| {
                (
                    g.success,
                    g.pushes_run,
                    g.penetration_mm.to_bits(),
                    g.contacts,
                    g.error.clone(),
                )
            })
            .collect()
    };
    assert_eq!(rest(&one), rest(&two));
    assert_eq!(rest(&one), rest(&three));
}
