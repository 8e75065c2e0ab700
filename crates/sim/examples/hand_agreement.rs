//! The built-in hand against the URDF's own meshes (../shared sr_grasp_description) on the same grasps:
//! GenDexGrasp's apple grasps (made on the real meshes) and the project's training grasps on three
//! objects, the first N of each. Per set: median and mean penetration on each hand, the largest
//! per-grasp penetration difference, and the per-grasp agreement of the `isaac` and `strict`
//! verdicts and of the clean verdict; beside it, as the test's own floor, the agreement of the URDF
//! hand with itself when the root moves by one step of the evaluation grid (0.1 mm along x).
//! Needs ../shared/data.
//! `cargo run --release -p sim --example hand_agreement [-- N]`.

mod common;

use std::time::Instant;

use hand::HandModel;
use sim::job::{load_hand, multidex_mesh_path};
use sim::object::{DecompositionCache, ObjectModel};
use sim::protocol::Protocol;
use sim::report::GraspReport;
use sim::Evaluator;

/// Training objects compared (two train objects and one test object).
const TRAINING_OBJECTS: [&str; 3] = ["contactdb+apple", "ycb+baseball", "contactdb+rubber_duck"];

struct GraspSetOnObject {
    name: String,
    object: &'static str,
    grasps: Vec<Vec<f64>>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn agreement(a: &[GraspReport], b: &[GraspReport], f: fn(&GraspReport) -> bool) -> f64 {
    let same = a.iter().zip(b).filter(|(x, y)| f(x) == f(y)).count();
    100.0 * same as f64 / a.len() as f64
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some((data, n)) = common::data_and_count(64)? else {
        return Ok(());
    };
    let built_in = load_hand(None)?;
    let urdf = load_hand(Some(
        &data.join("shadowhand/sr_grasp_description/urdf/shadowhand.urdf"),
    ))?;
    let npy = data.join("reference/gendexgrasp_apple_grasps/apple_final_q.npy");
    let mut gendex = sim::grasp_input::read_grasps(&npy, &built_in)?.grasps;
    gendex.truncate(n);
    let mut sets = vec![GraspSetOnObject {
        name: "GenDexGrasp".into(),
        object: "contactdb+apple",
        grasps: gendex,
    }];
    for object in TRAINING_OBJECTS {
        sets.push(GraspSetOnObject {
            name: "training".into(),
            object,
            grasps: common::training_grasps(&built_in, object, n)?,
        });
    }
    let cache = DecompositionCache::in_memory();
    println!("| grasps | object | n | protocol | median pen. built-in / URDF (mm) | |d median| (mm) | mean pen. built-in / URDF (mm) | max per-grasp |d pen| (mm) | verdicts agree | clean verdicts agree | URDF vs URDF +0.1 mm: verdicts agree |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for set in &sets {
        let mesh = geom::load_mesh(multidex_mesh_path(
            &data.join("multidex/objects"),
            set.object,
        ))?;
        let object = ObjectModel::new(set.object, mesh, &cache)?;
        for protocol in [Protocol::Isaac, Protocol::Strict] {
            let clock = Instant::now();
            let run = |hand: &HandModel,
                       grasps: &[Vec<f64>]|
             -> Result<Vec<GraspReport>, sim::SimError> {
                let ev = Evaluator::new(protocol, sim::protocol::PUSH_STEPS, hand.clone())?;
                Ok(ev.evaluate(&object, grasps, 0))
            };
            let shifted: Vec<Vec<f64>> = set
                .grasps
                .iter()
                .map(|g| {
                    let mut g = g.clone();
                    g[0] += sim::grid::TRANSLATION_STEP;
                    g
                })
                .collect();
            let (a, b) = (run(&built_in, &set.grasps)?, run(&urdf, &set.grasps)?);
            let floor = run(&urdf, &shifted)?;
            let pen = |r: &[GraspReport]| r.iter().map(|g| g.penetration_mm).collect::<Vec<_>>();
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
            let (pa, pb) = (pen(&a), pen(&b));
            let largest = pa
                .iter()
                .zip(&pb)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            let (ma, mb) = (median(pa.clone()), median(pb.clone()));
            println!(
                "| {} | {} | {} | {} | {ma:.2} / {mb:.2} | {:.2} | {:.2} / {:.2} | {largest:.2} | {:.1}% | {:.1}% | {:.1}% |",
                set.name,
                set.object,
                set.grasps.len(),
                protocol.name(),
                (ma - mb).abs(),
                mean(&pa),
                mean(&pb),
                agreement(&a, &b, |g| g.success),
                agreement(&a, &b, |g| g.clean),
                agreement(&b, &floor, |g| g.success),
            );
            eprintln!(
                "{} {} {}: {:.1} s",
                set.name,
                set.object,
                protocol.name(),
                clock.elapsed().as_secs_f64()
            );
        }
    }
    Ok(())
}
