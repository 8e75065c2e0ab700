//! Per-grasp agreement of the two engines (docs/results/engines.md): GenDexGrasp's apple grasps,
//! the project's training grasps (`data/synth/grasps.json`, the first `N` of each of its first
//! objects) and any grasp files given after `N` as `GRASPS=MESH` (the first `N` grasps, all on
//! that mesh: what `gagrasp sample` writes), each under `isaac` and `strict`, on Rapier and on
//! MuJoCo.
//!
//! `cargo run --release -p synth --features mujoco --example engines -- [N] [--given-only] [GRASPS=MESH ...]`
//!
//! `--given-only` leaves out GenDexGrasp's and the training grasps. A row is named after the
//! grasp file's stem and the mesh's (`sampled (camera)` for `DIR/grasps.json=.../camera.stl`).
//!
//! A grasp *holds with margin* on an engine when it succeeds there with every displacement at
//! most half the limit (1 cm) and, under `strict`, every rotation at most half its limit (7.5
//! degrees): a verdict far from the edge, which a second engine should repeat. Under `strict` a
//! grasp holds *robustly* on an engine when it also passes there the four perturbed `strict` runs
//! the synthesis accepts by ([`synth::margin`]: root shifted 1 mm, turned 1 degree, joints closed
//! 0.01 rad, load raised by a fifth): a verdict that does not hang on the exact pose. The settle
//! columns give the median motion of the object while the fingers close, before any load
//! ([`sim::trial::SettleMotion`]).

use std::collections::BTreeMap;
use std::time::Instant;

use hand::HandModel;
use rayon::prelude::*;
use sim::grasp_input::read_grasps;
use sim::object::{DecompositionCache, ObjectModel};
use sim::protocol::{Protocol, ProtocolParams};
use sim::trial::SettleMotion;
use sim::{Engine, Evaluator, GraspReport};
use synth::margin::{MarginConfig, MarginTest};

/// Objects of the training set taken (in the file's order).
const TRAINING_OBJECTS: usize = 8;

struct Set {
    name: String,
    /// (object name, its mesh, grasps)
    groups: Vec<(String, std::path::PathBuf, Vec<Vec<f64>>)>,
}

fn holds_with_margin(params: &ProtocolParams, r: &GraspReport) -> bool {
    r.success
        && r.displacement_m
            .iter()
            .all(|&d| d <= params.max_displacement / 2.0)
        && params
            .max_rotation_deg
            .is_none_or(|limit| r.rotation_deg.iter().all(|&a| a <= limit / 2.0))
}

/// The median settle displacement (mm) and rotation (degrees) of `motions`.
fn median_motion(motions: &[SettleMotion]) -> String {
    let median = |f: fn(&SettleMotion) -> f64| {
        let mut v: Vec<f64> = motions.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    format!(
        "{:.1} mm, {:.0} deg",
        1e3 * median(|m| m.displacement_m),
        median(|m| m.rotation_deg)
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(data) = geom::shared_data_dir() else {
        println!("skipped: ../shared/data not found");
        return Ok(());
    };
    let n: usize = std::env::args()
        .nth(1)
        .map_or(Ok(16), |s| s.parse())
        .map_err(|e| format!("N: {e}"))?;
    let hand = HandModel::shadowhand()?;
    let objects_dir = data.join("multidex/objects");
    let mut sets = Vec::new();
    let given_only = std::env::args().nth(2).is_some_and(|a| a == "--given-only");
    let apple_mesh = sim::job::multidex_mesh_path(&objects_dir, "contactdb+apple");
    let npy = data.join("reference/gendexgrasp_apple_grasps/apple_final_q.npy");
    let mut apple = read_grasps(&npy, &hand)?.grasps;
    apple.truncate(n);
    sets.push(Set {
        name: "GenDexGrasp apple".into(),
        groups: vec![("contactdb+apple".into(), apple_mesh, apple)],
    });
    let training =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/synth/grasps.json");
    let set = read_grasps(&training, &hand)?;
    let mut groups: BTreeMap<String, Vec<Vec<f64>>> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    for (g, o) in set.grasps.into_iter().zip(set.objects) {
        let o = o.ok_or("a training grasp names no object")?;
        if !groups.contains_key(&o) {
            order.push(o.clone());
        }
        let group = groups.entry(o).or_default();
        if group.len() < n {
            group.push(g);
        }
    }
    let groups = order
        .into_iter()
        .map(|o| (sim::job::multidex_mesh_path(&objects_dir, &o), o))
        .filter(|(mesh, o)| {
            let exists = mesh.is_file();
            if !exists {
                eprintln!("training: no mesh for {o}, left out");
            }
            exists
        })
        .take(TRAINING_OBJECTS)
        .filter_map(|(mesh, o)| groups.remove(&o).map(|g| (o, mesh, g)))
        .collect();
    sets.push(Set {
        name: format!("training (data/synth, first {TRAINING_OBJECTS} objects)"),
        groups,
    });
    if given_only {
        sets.clear();
    }
    for arg in std::env::args().skip(2 + given_only as usize) {
        let (file, mesh) = arg
            .split_once('=')
            .ok_or_else(|| format!("{arg}: expected GRASPS=MESH"))?;
        let mut grasps = read_grasps(std::path::Path::new(file), &hand)?.grasps;
        grasps.truncate(n);
        let mesh = std::path::PathBuf::from(mesh);
        let name = mesh.file_stem().map_or_else(
            || mesh.display().to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        let stem = std::path::Path::new(file)
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        let kind = if stem == "grasps" {
            "sampled".into()
        } else {
            stem
        };
        sets.push(Set {
            name: format!("{kind} ({name})"),
            groups: vec![(name, mesh, grasps)],
        });
    }
    let cache = DecompositionCache::in_memory();
    println!(
        "| set | protocol | n | rapier holds | mujoco holds | agree | rapier holds with margin: mujoco agrees | mujoco holds with margin: rapier agrees | rapier holds robustly: mujoco agrees | mujoco holds robustly: rapier agrees | rapier settle motion (median) | mujoco settle motion (median) | rapier s | mujoco s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let margin_tests = Engine::ALL
        .into_iter()
        .map(|engine| {
            MarginTest::new(
                &hand,
                sim::protocol::PUSH_STEPS,
                MarginConfig::default(),
                engine,
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    for set in &sets {
        let objects: Vec<(ObjectModel, &Vec<Vec<f64>>)> = set
            .groups
            .iter()
            .map(|(name, mesh, g)| ObjectModel::load(name.clone(), mesh, &cache).map(|o| (o, g)))
            .collect::<Result<_, _>>()?;
        for protocol in Protocol::ALL {
            let params = protocol.params(sim::protocol::PUSH_STEPS);
            let evaluators = Engine::ALL
                .into_iter()
                .map(|engine| Evaluator::with_params(params, hand.clone())?.on(engine))
                .collect::<Result<Vec<_>, _>>()?;
            let mut seconds = [0.0; 2];
            let (mut total, mut held, mut agree) = (0, [0, 0], 0);
            let (mut margin, mut margin_agree) = ([0, 0], [0, 0]);
            let (mut robust, mut robust_agree) = ([0, 0], [0, 0]);
            let mut settle_motion: [Vec<SettleMotion>; 2] = [Vec::new(), Vec::new()];
            for (object, grasps) in &objects {
                let mut pair: [Vec<GraspReport>; 2] = [Vec::new(), Vec::new()];
                for (e, ev) in evaluators.iter().enumerate() {
                    let start = Instant::now();
                    pair[e] = ev.evaluate(object, grasps.iter(), 0);
                    seconds[e] += start.elapsed().as_secs_f64();
                }
                let [r, m] = &pair;
                // per engine, the grasps holding with margin there, for the perturbed runs
                let mut candidates: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
                for (k, (a, b)) in r.iter().zip(m).enumerate() {
                    if a.error.is_some() || b.error.is_some() {
                        eprintln!("error: {:?} / {:?}", a.error, b.error);
                        continue;
                    }
                    total += 1;
                    settle_motion[0].extend(a.settle);
                    settle_motion[1].extend(b.settle);
                    held[0] += a.success as usize;
                    held[1] += b.success as usize;
                    agree += (a.success == b.success) as usize;
                    for (e, (x, y)) in [(a, b), (b, a)].into_iter().enumerate() {
                        if holds_with_margin(&params, x) {
                            margin[e] += 1;
                            margin_agree[e] += y.success as usize;
                            candidates[e].push(k);
                        }
                    }
                }
                if protocol == Protocol::Strict {
                    for (e, other) in [m, r].into_iter().enumerate() {
                        let robust_ones: Vec<usize> = candidates[e]
                            .par_iter()
                            .filter(|&&k| {
                                margin_tests[e].run(&evaluators[e], object, &grasps[k]).held
                            })
                            .copied()
                            .collect();
                        robust[e] += robust_ones.len();
                        robust_agree[e] +=
                            robust_ones.iter().filter(|&&k| other[k].success).count();
                    }
                }
            }
            let pct = |a: usize, b: usize| {
                if b == 0 {
                    "-".to_string()
                } else {
                    format!("{a}/{b} ({:.0}%)", 100.0 * a as f64 / b as f64)
                }
            };
            println!(
                "| {} | {} | {total} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.1} |",
                set.name,
                protocol.name(),
                pct(held[0], total),
                pct(held[1], total),
                pct(agree, total),
                pct(margin_agree[0], margin[0]),
                pct(margin_agree[1], margin[1]),
                pct(robust_agree[0], robust[0]),
                pct(robust_agree[1], robust[1]),
                median_motion(&settle_motion[0]),
                median_motion(&settle_motion[1]),
                seconds[0],
                seconds[1]
            );
        }
    }
    Ok(())
}
