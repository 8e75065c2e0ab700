//! Where one grasp's test spends its time: surface measurement, squeeze, scene building, settle and
//! the six pushes, summed over the first N GenDexGrasp apple grasps on one thread, for both variants.
//! It also prints how far each settled scene is from rest (the speed of the fastest finger joint
//! and of the object over one more settle step, outside the timings, after which the settled state
//! is restored): the reason the test cannot stop a phase early once nothing moves.
//! Needs ../shared/data. `cargo run --release -p sim --example phases [-- N]`.

mod common;

use std::time::{Duration, Instant};

use sim::contact::{SurfaceContact, CONTACT_DISTANCE};
use sim::job::{load_hand, multidex_mesh_path};
use sim::object::{DecompositionCache, ObjectModel};
use sim::protocol::{Protocol, ProtocolParams};
use sim::scene::Scene;
use sim::squeeze::squeeze_targets;
use sim::trial::{push_test, settle, settle_step, Pushes};
use sim::Evaluator;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some((data, n)) = common::data_and_count(16)? else {
        return Ok(());
    };
    if n == 0 {
        return Err("N: at least one grasp is needed".into());
    }
    let hand = load_hand(None)?;
    let apple = ObjectModel::load(
        "contactdb+apple",
        &multidex_mesh_path(&data.join("multidex/objects"), "contactdb+apple"),
        &DecompositionCache::in_memory(),
    )?;
    let npy = data.join("reference/gendexgrasp_apple_grasps/apple_final_q.npy");
    let mut grasps = sim::grasp_input::read_grasps(&npy, &hand)?.grasps;
    grasps.truncate(n);
    for protocol in [Protocol::Isaac, Protocol::Strict] {
        let ev = Evaluator::new(protocol, sim::protocol::PUSH_STEPS, hand.clone())?;
        let rig = sim::rig::HandRig::new(&hand)?;
        let mut t = [Duration::ZERO; 5];
        let mut ok = 0;
        let mut unrest = Vec::with_capacity(n);
        for (i, raw) in grasps.iter().enumerate() {
            let g = apple.frame().grasp(&ev.validate(i, raw)?, hand.decoding());
            let mut clock = Instant::now();
            let mut lap = |k: usize, clock: &mut Instant| {
                t[k] += clock.elapsed();
                *clock = Instant::now();
            };
            let contact = SurfaceContact::measure(&hand, &apple, &g, CONTACT_DISTANCE)?;
            lap(0, &mut clock);
            let targets = squeeze_targets(&ev.params().squeeze, &hand, &g, &contact)?;
            lap(1, &mut clock);
            let mut scene = Scene::with_hand(ev.params(), &apple, &hand, &rig, &g, &targets)?;
            lap(2, &mut clock);
            settle(ev.params(), &mut scene);
            lap(3, &mut clock);
            unrest.push(speeds_after_settle(ev.params(), &mut scene));
            clock = Instant::now();
            ok += push_test(ev.params(), &apple, &mut scene, Pushes::UntilFailure).success as usize;
            lap(4, &mut clock);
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
        let spread = |k: usize| {
            let mut v: Vec<f64> = unrest.iter().map(|s| s[k]).collect();
            v.sort_by(f64::total_cmp);
            (v[v.len() / 2], v[0], v[v.len() - 1])
        };
        let (jm, jlo, jhi) = spread(0);
        let (om, olo, ohi) = spread(1);
        println!(
            "  after the settle (median, min, max over grasps): fastest finger joint \
             {jm:.3}, {jlo:.3}, {jhi:.3} rad/s; object {:.2}, {:.2}, {:.2} mm/s",
            1e3 * om,
            1e3 * olo,
            1e3 * ohi
        );
    }
    Ok(())
}

/// The speed (rad/s) of the fastest finger joint and the speed (m/s) of the object's origin over
/// one more settle step of the settled `scene`, which is then restored.
fn speeds_after_settle(params: &ProtocolParams, scene: &mut Scene) -> [f64; 2] {
    let settled = scene.snapshot();
    let (q0, x0) = (scene.joint_coordinates(), scene.object_pose().translation);
    scene.step(settle_step(params));
    let joint = q0
        .iter()
        .zip(scene.joint_coordinates())
        .map(|(a, b)| (b - a).abs())
        .filter(|d| d.is_finite())
        .fold(0.0, f64::max);
    let object = (scene.object_pose().translation - x0).length();
    scene.restore(&settled);
    [joint / params.dt, object as f64 / params.dt]
}
