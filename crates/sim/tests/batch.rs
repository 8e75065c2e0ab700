//! Batches: bad grasps become per-grasp errors while the rest is evaluated; a bad whole input (a
//! mesh, an empty or conflicting grasp file) or a run that scores nothing fails naming it; the clean
//! verdict; results are bit-identical whatever the thread count.

mod common;

use std::path::PathBuf;

use hand::HandModel;
use sim::job::{run_eval, EvalJob};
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
        rows.push(serde_json::json!(common::jittered(&grasp, k)));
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
    let mut args = EvalJob::new(&grasps, Protocol::Isaac);
    args.object = Some(mesh_path);
    let report = run_eval(&args).unwrap();
    assert_eq!(report.n, 7);
    assert_eq!(report.errors, 3);
    for r in &report.per_grasp[..4] {
        assert!(r.error.is_none(), "{:?}", r.error);
        assert!((1..=6).contains(&r.pushes_run), "{}", r.pushes_run);
        let run = r.displacement_m.iter().filter(|d| d.is_finite()).count();
        assert_eq!(run, r.pushes_run, "{r:?}");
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

/// The error of `run_eval(args)`, which must fail.
fn failure(args: &EvalJob) -> String {
    match run_eval(args) {
        Ok(report) => panic!("expected a failure, got a report of {} grasps", report.n),
        Err(e) => e.to_string(),
    }
}

#[test]
fn an_unusable_object_fails_the_run_naming_it() {
    let hand = HandModel::shadowhand().unwrap();
    let (rows, mesh) = batch(&hand);
    let dir = temp_dir("objects");
    let objects = dir.join("objects");
    let good = objects.join("test").join("box").join("box.stl");
    let flat = objects.join("test").join("flat").join("flat.stl");
    let truncated = objects.join("test").join("cut").join("cut.stl");
    for p in [&good, &flat, &truncated] {
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    }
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
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    for (other, expect) in [
        ("test+flat", "test+flat"),
        ("test+missing", "missing.stl"),
        ("test+cut", "cut.stl"),
    ] {
        let names = vec!["test+box", other, "test+box"];
        let grasps = write_inputs(&dir, &rows[..3], Some(names));
        let mut args = EvalJob::new(&grasps, Protocol::Isaac);
        args.objects = Some(objects.clone());
        let e = failure(&args);
        assert!(e.contains(expect), "{other}: {e}");
    }
    let grasps = write_inputs(&dir, &rows[..3], None);
    let mut args = EvalJob::new(&grasps, Protocol::Isaac);
    args.object = Some(dir.join("nowhere.stl"));
    let e = failure(&args);
    assert!(e.contains("nowhere.stl"), "{e}");
}

#[test]
fn a_run_that_scores_nothing_fails_with_the_first_reasons() {
    let hand = HandModel::shadowhand().unwrap();
    let (rows, mesh) = batch(&hand);
    let dir = temp_dir("nothing");
    let mesh_path = dir.join("box.stl");
    geom::write_binary_stl(&mesh_path, &mesh).unwrap();
    let mut args = EvalJob::new(write_inputs(&dir, &rows[4..], None), Protocol::Isaac);
    args.object = Some(mesh_path.clone());
    let e = failure(&args);
    assert!(
        e.contains("3 of 3 grasps could not be evaluated")
            && e.contains("not finite")
            && e.contains("30 floats")
            && e.contains("FFJ3"),
        "{e}"
    );
    let mut args = EvalJob::new(write_inputs(&dir, &[], None), Protocol::Isaac);
    args.object = Some(mesh_path);
    let e = failure(&args);
    assert!(e.contains("holds no grasps"), "{e}");
}

#[test]
fn one_mesh_for_grasps_naming_several_objects_is_refused() {
    let hand = HandModel::shadowhand().unwrap();
    let (rows, mesh) = batch(&hand);
    let dir = temp_dir("names");
    let mesh_path = dir.join("box.stl");
    geom::write_binary_stl(&mesh_path, &mesh).unwrap();
    let grasps = write_inputs(&dir, &rows[..2], Some(vec!["test+box", "test+cup"]));
    let mut args = EvalJob::new(&grasps, Protocol::Isaac);
    args.object = Some(mesh_path.clone());
    let e = failure(&args);
    assert!(e.contains("2 objects") && e.contains("--objects"), "{e}");
    // one name is fine: the rows carry it
    let grasps = write_inputs(&dir, &rows[..2], Some(vec!["test+box", "test+box"]));
    let mut args = EvalJob::new(&grasps, Protocol::Isaac);
    args.object = Some(mesh_path);
    let report = run_eval(&args).unwrap();
    assert!(report.per_grasp.iter().all(|r| r.object == "test+box"));
}

#[test]
fn duplicate_joint_names_are_refused() {
    let hand = HandModel::shadowhand().unwrap();
    let (rows, mesh) = batch(&hand);
    let dir = temp_dir("joints");
    let mesh_path = dir.join("box.stl");
    geom::write_binary_stl(&mesh_path, &mesh).unwrap();
    let mut names: Vec<String> = hand.joint_names().iter().map(|n| n.to_string()).collect();
    names[1] = names[names.len() - 1].clone();
    let file =
        serde_json::json!({"layout": "multidex33", "joint_names": names, "grasps": &rows[..2]});
    let path = dir.join("dup.json");
    std::fs::write(&path, serde_json::to_vec(&file).unwrap()).unwrap();
    let mut args = EvalJob::new(&path, Protocol::Isaac);
    args.object = Some(mesh_path);
    let e = failure(&args);
    assert!(
        e.contains("dup.json") && e.contains("appears twice") && e.contains(&names[1]),
        "{e}"
    );
}

#[test]
fn clean_needs_success_within_the_penetration_bound() {
    let hand = HandModel::shadowhand().unwrap();
    let (grasp, object) = common::pinch(&hand, common::GAP);
    let dir = temp_dir("clean");
    let mesh_path = dir.join("box.stl");
    geom::write_binary_stl(&mesh_path, object.mesh()).unwrap();
    // the eight shifts of a marginal pinch clear of the box, then the hand moved along the pad line
    // 4 and 6 mm past the point where one tip's surface samples touch the box (its rounded tip sinks
    // about 1 mm less than that)
    let mut rows: Vec<serde_json::Value> = (0..8)
        .map(|k| serde_json::json!(common::jittered(&grasp, k)))
        .collect();
    for inside in [0.004, 0.006] {
        let mut g = grasp.clone();
        g[0] += common::GAP + inside;
        rows.push(serde_json::json!(g));
    }
    let mut args = EvalJob::new(write_inputs(&dir, &rows, None), Protocol::Isaac);
    args.object = Some(mesh_path);
    let loose = |args: &EvalJob, bound: f64| {
        let report = run_eval(args).unwrap();
        assert_eq!(report.max_penetration_mm, bound);
        for r in &report.per_grasp {
            assert_eq!(r.clean, r.success && r.penetration_mm <= bound, "{r:?}");
        }
        let clean = report.per_grasp.iter().filter(|g| g.clean).count();
        assert!((report.clean_success_rate - clean as f64 / report.n as f64).abs() < 1e-12);
        assert!(report.table().contains("clean"));
        report
    };
    let strict_bound = loose(&args, 2.0);
    assert!(strict_bound.per_grasp[..8].iter().any(|r| r.clean));
    for r in &strict_bound.per_grasp[8..] {
        assert!(r.penetration_mm > 2.0 && !r.clean, "{r:?}");
    }
    args.max_penetration_mm = 10.0;
    let wide = loose(&args, 10.0);
    for r in &wide.per_grasp {
        assert_eq!(r.clean, r.success);
    }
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
