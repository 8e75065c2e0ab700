//! Facts every engine of the build must show on real grasps: GenDexGrasp's first 64 apple grasps
//! hold at least 95% of the time under `isaac`, and the same grasps moved 30 cm away from the
//! object hold nothing in either variant. Rapier, and MuJoCo with the `mujoco` feature. Needs
//! ../shared/data (skips without it).

use hand::HandModel;
use sim::grasp_input::read_grasps;
use sim::object::{DecompositionCache, ObjectModel};
use sim::protocol::Protocol;
use sim::{Engine, Evaluator};

/// The engines of this build.
fn engines() -> impl Iterator<Item = Engine> {
    Engine::ALL.into_iter().filter(|e| e.is_available())
}

/// GenDexGrasp's first `n` apple grasps and the apple.
fn apple(n: usize) -> Option<(HandModel, ObjectModel, Vec<Vec<f64>>)> {
    let Some(data) = geom::shared_data_dir() else {
        eprintln!("skipped: ../shared/data not found");
        return None;
    };
    let hand = HandModel::shadowhand().unwrap();
    let npy = data.join("reference/gendexgrasp_apple_grasps/apple_final_q.npy");
    let mut grasps = read_grasps(&npy, &hand).unwrap().grasps;
    grasps.truncate(n);
    let mesh = sim::job::multidex_mesh_path(&data.join("multidex/objects"), "contactdb+apple");
    let object =
        ObjectModel::load("contactdb+apple", &mesh, &DecompositionCache::in_memory()).unwrap();
    Some((hand, object, grasps))
}

#[test]
fn gendexgrasp_apple_grasps_hold_95_percent_under_isaac_on_every_engine() {
    let Some((hand, object, grasps)) = apple(64) else {
        return;
    };
    for engine in engines() {
        let ev = Evaluator::new(Protocol::Isaac, 60, hand.clone())
            .unwrap()
            .on(engine)
            .unwrap();
        let rows = ev.evaluate(&object, &grasps, 0);
        assert!(rows.iter().all(|r| r.error.is_none()), "{engine}: {rows:?}");
        let held = rows.iter().filter(|r| r.success).count();
        assert!(
            held * 100 >= 95 * rows.len(),
            "{engine}: {held} of {}",
            rows.len()
        );
        assert_eq!(ev.report(rows).engine, engine);
    }
}

#[test]
fn grasps_30_cm_away_hold_nothing_on_every_engine() {
    let Some((hand, object, grasps)) = apple(8) else {
        return;
    };
    let far: Vec<Vec<f64>> = grasps
        .iter()
        .map(|g| {
            let mut g = g.clone();
            g[0] += 0.3;
            g
        })
        .collect();
    for engine in engines() {
        for protocol in Protocol::ALL {
            let ev = Evaluator::new(protocol, 60, hand.clone())
                .unwrap()
                .on(engine)
                .unwrap();
            let rows = ev.evaluate(&object, &far, 0);
            // untouched, the object stays where it is while the fingers close
            assert!(
                rows.iter().all(|r| r.error.is_none()
                    && !r.success
                    && r.contacts == 0
                    && r.settle
                        .is_some_and(|m| m.displacement_m < 1e-9 && m.rotation_deg < 1e-6)),
                "{engine} {}: {rows:?}",
                protocol.name()
            );
        }
    }
}
