//! Where one grasp's test spends its time: surface measurement, squeeze, scene building, settle and
//! the six pushes, summed over the first N GenDexGrasp apple grasps on one thread, for both variants.
//! Needs ../shared/data. `cargo run --release -p sim --example phases [-- N]`.

use std::time::{Duration, Instant};

use sim::cli::{load_hand, multidex_mesh_path};
use sim::contact::{SurfaceContact, CONTACT_DISTANCE};
use sim::object::{DecompositionCache, ObjectModel};
use sim::protocol::Protocol;
use sim::scene::Scene;
use sim::squeeze::squeeze_targets;
use sim::trial::{push_test, settle, Pushes};
use sim::Evaluator;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(data) = geom::shared_data_dir() else {
        println!("skipped: ../shared/data not found");
        return Ok(());
    };
    let n: usize = std::env::args()
        .nth(1)
        .map_or(Ok(16), |s| s.parse())
        .map_err(|e| format!("N: {e}"))?;
    let hand = load_hand(None)?;
    let apple = ObjectModel::load(
        "contactdb+apple",
        &multidex_mesh_path(&data.join("multidex/objects"), "contactdb+apple"),
        &DecompositionCache::in_memory(),
    )?;
    let array =
        hand::io::read_npy(data.join("reference/gendexgrasp_apple_grasps/apple_final_q.npy"))?;
    let hand::io::NpyArray::Numeric { shape, data: flat } = array else {
        return Err("apple grasps are not numeric".into());
    };
    let grasps: Vec<Vec<f64>> = flat
        .chunks(shape[shape.len() - 1])
        .take(n)
        .map(<[f64]>::to_vec)
        .collect();
    for protocol in [Protocol::Isaac, Protocol::Strict] {
        let ev = Evaluator::new(protocol, 60, hand.clone())?;
        let rig = sim::rig::HandRig::new(&hand)?;
        let mut t = [Duration::ZERO; 5];
        let mut ok = 0;
        for (i, raw) in grasps.iter().enumerate() {
            let g = ev.validate(i, raw)?;
            let mut clock = Instant::now();
            let mut lap = |k: usize, t: &mut [Duration; 5]| {
                t[k] += clock.elapsed();
                clock = Instant::now();
            };
            let contact = SurfaceContact::measure(&hand, &apple, &g, CONTACT_DISTANCE)?;
            lap(0, &mut t);
            let targets = squeeze_targets(&ev.params().squeeze, &hand, &g, &contact)?;
            lap(1, &mut t);
            let mut scene = Scene::with_hand(ev.params(), &apple, &hand, &rig, &g, &targets)?;
            lap(2, &mut t);
            settle(ev.params(), &mut scene);
            lap(3, &mut t);
            ok += push_test(ev.params(), &apple, &mut scene, Pushes::UntilFailure).success as usize;
            lap(4, &mut t);
        }
        let total: f64 = t.iter().map(Duration::as_secs_f64).sum();
        println!(
            "{}: {ok}/{n} succeed, {:.1} grasps/s on one thread",
            protocol.name(),
            n as f64 / total
        );
        for (name, d) in ["measure", "squeeze", "scene", "settle", "pushes"]
            .iter()
            .zip(&t)
        {
            println!(
                "  {name:<8} {:>8.1} ms/grasp {:>5.1}%",
                1e3 * d.as_secs_f64() / n as f64,
                100.0 * d.as_secs_f64() / total
            );
        }
    }
    Ok(())
}
