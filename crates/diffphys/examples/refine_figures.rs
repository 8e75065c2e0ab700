//! Before/after figures of `refine` on GenDexGrasp's apple grasps and on perturbed copies of them:
//! L_phys, L_stability, L_pen, and the `sim` evaluator's success (isaac and strict, 60 push steps) and
//! penetration, for each penetration weight `a3` given (0 is the paper's L_phys; the default list is
//! 0 and [`PhysConfig::REFINEMENT_PENETRATION_WEIGHT`]).
//! Usage: `cargo run -p diffphys --release --example refine_figures -- [N] [ITERS] [A3 ...]`.

use diffphys::{refine, FieldOptions, ObjectField, PhysConfig, PhysLoss, RefineOptions};
use hand::{Grasp, HandModel};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use sim::{DecompositionCache, Evaluator, ObjectModel, Protocol};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(Ok(32), |s| s.parse())?;
    let iters: usize = args.get(2).map_or(Ok(100), |s| s.parse())?;
    let mut weights = args[3.min(args.len())..]
        .iter()
        .map(|s| s.parse::<f64>())
        .collect::<Result<Vec<_>, _>>()?;
    if weights.is_empty() {
        weights = vec![0.0, PhysConfig::REFINEMENT_PENETRATION_WEIGHT];
    }
    let data = geom::shared_data_dir().ok_or("../shared/data not found")?;
    let mesh_path = data.join("multidex/objects/contactdb/apple/apple.stl");
    let mesh = geom::load_mesh(&mesh_path)?;
    let field = ObjectField::from_mesh(&mesh, &FieldOptions::default())?;
    let hand = HandModel::shadowhand()?;
    let csv =
        std::fs::read_to_string(data.join("reference/gendexgrasp_apple_grasps/apple_final_q.csv"))?;
    let mut original = Vec::new();
    for l in csv.lines().skip(1).take(n) {
        let v = l
            .split(',')
            .skip(3)
            .map(str::parse)
            .collect::<Result<Vec<f64>, _>>()?;
        original.push(Grasp::from_slice(&v, 24)?);
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let dt = Normal::new(0.0, 0.005)?;
    let dq = Normal::new(0.0, 0.1)?;
    let perturbed: Vec<Grasp> = original
        .iter()
        .map(|g| {
            let mut p = g.clone();
            p.translation
                .iter_mut()
                .for_each(|t| *t += dt.sample(&mut rng));
            p.joints.iter_mut().for_each(|q| *q += dq.sample(&mut rng));
            p
        })
        .collect();
    let options = RefineOptions {
        iters,
        ..RefineOptions::default()
    };
    let object = ObjectModel::new("contactdb+apple", mesh, &DecompositionCache::in_memory())?;
    let evaluators = [
        Evaluator::new(Protocol::Isaac, sim::protocol::PUSH_STEPS, hand.clone())?,
        Evaluator::new(Protocol::Strict, sim::protocol::PUSH_STEPS, hand.clone())?,
    ];
    let stats = |ev: &Evaluator, grasps: &[Vec<f64>]| {
        let r = ev.evaluate(&object, grasps, 0);
        let ok = r.iter().filter(|g| g.success).count();
        let valid: Vec<_> = r.iter().filter(|g| g.error.is_none()).collect();
        let pen = valid.iter().map(|g| g.penetration_mm).sum::<f64>() / valid.len().max(1) as f64;
        (ok, r.len() - valid.len(), pen)
    };
    for (label, set) in [
        ("GenDexGrasp apple", &original),
        ("perturbed apple (t 5 mm, q 0.1 rad)", &perturbed),
    ] {
        let before: Vec<Vec<f64>> = set.iter().map(Grasp::to_vec).collect();
        let base: Vec<_> = evaluators.iter().map(|ev| stats(ev, &before)).collect();
        println!("## {label}: {} grasps, {iters} iterations", set.len());
        for (ev, (s0, e0, p0)) in evaluators.iter().zip(&base) {
            println!(
                "before {:?}: success {s0}/{n} (rejected {e0}); mean penetration {p0:.2} mm",
                ev.params().protocol
            );
        }
        for &a3 in &weights {
            let config = PhysConfig {
                penetration_weight: a3,
                ..PhysConfig::default()
            };
            let loss = PhysLoss::new(&field, &hand, config)?;
            let t = std::time::Instant::now();
            let out = refine(&loss, set, &options)?
                .into_iter()
                .collect::<Result<Vec<_>, _>>()?;
            let secs = t.elapsed().as_secs_f64();
            let k = out.len() as f64;
            let mean =
                |f: &dyn Fn(&diffphys::RefineOutcome) -> f64| out.iter().map(f).sum::<f64>() / k;
            println!("### a3 = {a3} (refined in {secs:.1} s)");
            println!(
                "L_phys {:.4} -> {:.4}; L_stability {:.4} -> {:.4}; L_limit {:.3} -> {:.3}; L_pen {:.3} -> {:.3}; field depth {:.2} -> {:.2} mm",
                mean(&|o| o.before.loss),
                mean(&|o| o.after.loss),
                mean(&|o| o.before.stability),
                mean(&|o| o.after.stability),
                mean(&|o| o.before.limit),
                mean(&|o| o.after.limit),
                mean(&|o| o.before.penetration),
                mean(&|o| o.after.penetration),
                1e3 * mean(&|o| o.before.max_depth),
                1e3 * mean(&|o| o.after.max_depth),
            );
            let after: Vec<Vec<f64>> = out.iter().map(|o| o.grasp.to_vec()).collect();
            for (ev, (s0, e0, p0)) in evaluators.iter().zip(&base) {
                let (s1, e1, p1) = stats(ev, &after);
                println!(
                    "{:?}: success {s0}/{n} -> {s1}/{n} (rejected {e0} -> {e1}); mean penetration {p0:.2} mm -> {p1:.2} mm",
                    ev.params().protocol
                );
            }
        }
    }
    Ok(())
}
