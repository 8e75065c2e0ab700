//! `run_refine`: round trips through the project's JSON grasp file (and reads its .npz form and
//! MultiDex .pt), and typed errors for bad inputs.

mod common;

use diffphys::job::{run_refine, RefineJob, RefineSettings};
use diffphys::DiffPhysError;
use hand::io::{GraspFile, MultiDexFile, MultiDexItem};

fn args(dir: &std::path::Path, data: &std::path::Path) -> RefineJob {
    RefineJob {
        grasps: dir.join("in.json"),
        object: data.join("multidex/objects/contactdb/apple/apple.stl"),
        out: dir.join("out.json"),
        settings: RefineSettings {
            iters: 2,
            sdf_resolution: 24,
            ..RefineSettings::default()
        },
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
        settings: RefineSettings {
            step: Some(f64::NAN),
            ..a.settings.clone()
        },
        ..a.clone()
    };
    let e = run_refine(&bad_step).expect_err("NaN step");
    assert!(e.to_string().contains("refine.step"), "{e}");

    // the .npz and MultiDex .pt forms of the same grasps are read as well
    let file = GraspFile::new(&hand, &set, vec!["contactdb+apple".into(); 3]);
    file.write_npz(dir.join("in.npz")).expect("write npz");
    let items = set
        .iter()
        .map(|g| MultiDexItem {
            q: g.to_vec(),
            object: "contactdb+apple".into(),
            robot: "shadowhand".into(),
            object_rotation: None,
        })
        .collect();
    MultiDexFile::new("shadowhand", items)
        .write(dir.join("in.pt"))
        .expect("write pt");
    for input in ["in.npz", "in.pt"] {
        let job = RefineJob {
            grasps: dir.join(input),
            ..a.clone()
        };
        let report = run_refine(&job).unwrap_or_else(|e| panic!("{input}: {e}"));
        assert_eq!(report.grasps, 3, "{input}");
        let out = GraspFile::read(&a.out).expect("output is a grasp file");
        assert_eq!(
            out.objects,
            vec!["contactdb+apple".to_string(); 3],
            "{input}"
        );
    }

    // a joint far outside its limits is refused, naming the grasp and the joint
    let mut wild = grasps.clone();
    wild[1][9 + 5] = 100.0;
    let wild_set = hand::GraspSet::from_rows(hand.dof(), &wild).expect("grasp rows");
    GraspFile::new(&hand, &wild_set, vec!["contactdb+apple".into(); 3])
        .write(dir.join("wild.json"))
        .expect("write input");
    let e = run_refine(&RefineJob {
        grasps: dir.join("wild.json"),
        ..a.clone()
    })
    .expect_err("joint at 100 rad");
    let joint = hand.joint_names()[5].to_string();
    assert!(
        e.to_string().contains("grasp 1") && e.to_string().contains(&joint),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
