//! The note's figures: the real MultiDex grasp on contactdb+alarm_clock and the 1,664 GenDexGrasp apple
//! grasps under both variants. Needs ../shared/data. Run in release:
//! `cargo run --release -p sim --example figures [-- --hand builtin|urdf] [--limit N]`.

use std::time::Instant;

use sim::job::load_hand;
use sim::object::{DecompositionCache, ObjectModel};
use sim::protocol::Protocol;
use sim::Evaluator;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(data) = geom::shared_data_dir() else {
        println!("skipped: ../shared/data not found");
        return Ok(());
    };
    let args: Vec<String> = std::env::args().collect();
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let limit: usize = flag("--limit")
        .and_then(|v| v.parse().ok())
        .unwrap_or(usize::MAX);
    let urdf = data.join("shadowhand/sr_grasp_description/urdf/shadowhand.urdf");
    let hand = match flag("--hand").as_deref() {
        Some("urdf") => load_hand(Some(&urdf))?,
        _ => load_hand(None)?,
    };
    println!(
        "hand: {} ({} surface points)",
        hand.name(),
        hand.surface().points.len()
    );
    let cache = DecompositionCache::in_memory();
    let objects = data.join("multidex/objects");

    let reference: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(
        data.join("reference/fk_reference.json"),
    )?)?;
    let q: Vec<f64> = reference["real_multidex_sample"]["q33"]
        .as_array()
        .ok_or("no q33")?
        .iter()
        .filter_map(|v| v.as_f64())
        .collect();
    let t0 = Instant::now();
    let clock = ObjectModel::load(
        "contactdb+alarm_clock",
        &sim::job::multidex_mesh_path(&objects, "contactdb+alarm_clock"),
        &cache,
    )?;
    println!(
        "alarm_clock: {} convex parts ({:.2} s)",
        clock.decomposition().parts.len(),
        t0.elapsed().as_secs_f64()
    );
    for protocol in [Protocol::Isaac, Protocol::Strict] {
        let ev = Evaluator::new(protocol, sim::protocol::PUSH_STEPS, hand.clone())?;
        let r = ev.evaluate_one(&clock, 0, &q);
        println!(
            "alarm_clock {:>6}: success {} displacement_mm {:?} rotation_deg {:?} penetration {:.2} mm, contacts {} {}",
            protocol.name(),
            r.success,
            r.displacement_m.map(|d| (d * 1e4).round() / 10.0),
            r.rotation_deg.map(|d| (d * 10.0).round() / 10.0),
            r.penetration_mm,
            r.contacts,
            r.error.unwrap_or_default()
        );
    }

    let apple = ObjectModel::load(
        "contactdb+apple",
        &sim::job::multidex_mesh_path(&objects, "contactdb+apple"),
        &cache,
    )?;
    let npy = data.join("reference/gendexgrasp_apple_grasps/apple_final_q.npy");
    let mut grasps = sim::grasp_input::read_grasps(&npy, &hand)?.grasps;
    grasps.truncate(limit);
    println!(
        "apple: {} grasps, {} convex parts, {} threads",
        grasps.len(),
        apple.decomposition().parts.len(),
        rayon::current_num_threads()
    );
    for protocol in [Protocol::Isaac, Protocol::Strict] {
        let ev = Evaluator::new(protocol, sim::protocol::PUSH_STEPS, hand.clone())?;
        let t = Instant::now();
        let rows = ev.evaluate(&apple, &grasps, 0);
        let secs = t.elapsed().as_secs_f64();
        let report = ev.report(rows);
        if let Some(e) = report.per_grasp.iter().find_map(|r| r.error.clone()) {
            println!("first error: {e}");
        }
        print!("{}", report.table());
        println!(
            "{}: {:.1} grasps/s\n",
            protocol.name(),
            grasps.len() as f64 / secs
        );
    }
    Ok(())
}
