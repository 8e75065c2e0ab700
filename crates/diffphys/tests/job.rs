//! `run_refine`: round trip through the project's JSON grasp file, and typed errors for bad inputs.

mod common;

use diffphys::job::{run_refine, RefineJob};
use diffphys::DiffPhysError;
use hand::io::GraspFile;

fn args(dir: &std::path::Path, data: &std::path::Path) -> RefineJob {
    RefineJob {
        grasps: dir.join("in.json"),
        object: data.join("multidex/objects/contactdb/apple/apple.stl"),
        iters: 2,
        out: dir.join("out.json"),
        step: None,
        sdf_resolution: 24,
        sdf_cache: None,
    }
}

#[test]
fn refine_writes_the_same_grasps_refined_and_rejects_bad_inputs() {
    let Some(data) = common::data("run_refine") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("diffphys-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let hand = common::hand(8);
    let grasps: Vec<Vec<f64>> = common::apple_grasps(&data, 3)
        .iter()
        .map(|g| g.to_vec())
        .collect();
    let set = hand::GraspSet::from_rows(hand.dof(), &grasps).expect("grasp rows");
    GraspFile::new(&hand, &set, vec!["contactdb+apple".into(); 3])
        .write(dir.join("in.json"))
        .expect("write input");
    let a = args(&dir, &data);
    let report = run_refine(&a).expect("refine runs");
    assert_eq!(report.grasps, 3);
    assert!(report.mean_loss_after.is_finite() && report.mean_loss_before.is_finite());
    let out = GraspFile::read(&a.out).expect("output is a grasp file");
    assert_eq!(out.objects, vec!["contactdb+apple".to_string(); 3]);
    assert_eq!(out.grasps.len(), 3);
    assert!(out.grasps.iter().zip(&grasps).any(|(x, y)| x != y));

    let missing = RefineJob {
        grasps: dir.join("nope.json"),
        ..a.clone()
    };
    let e = run_refine(&missing).expect_err("missing grasp file");
    assert!(matches!(e, DiffPhysError::Hand(_)) && e.to_string().contains("nope.json"));
    let no_mesh = RefineJob {
        object: dir.join("nope.stl"),
        ..a.clone()
    };
    let e = run_refine(&no_mesh).expect_err("missing mesh");
    assert!(matches!(e, DiffPhysError::Geom(_)) && e.to_string().contains("nope.stl"));
    let bad_step = RefineJob {
        step: Some(f64::NAN),
        ..a
    };
    let e = run_refine(&bad_step).expect_err("NaN step");
    assert!(e.to_string().contains("refine.step"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
