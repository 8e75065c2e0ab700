//! Where synthesis attempts are lost and where their time goes: for each object, `N` attempts
//! (the job's default configuration), timing the optimiser, `isaac`, `strict` and the perturbed
//! runs separately, and printing the share passing each stage grouped by features of the
//! optimised grasp (its force-closure residual, whether the thumb touches).
//!
//! `cargo run --release -p synth --example funnel -- <objects dir> <N> <dataset+name>...`, with the
//! optimiser's steps, the force-closure weight, the contact count and the initial palm gap range
//! (m) from `FUNNEL_STEPS`, `FUNNEL_FC`, `FUNNEL_CONTACTS`, `FUNNEL_GAP_MIN`, `FUNNEL_GAP_MAX`, the
//! wrap weight for every object from `FUNNEL_WRAP` (default: the job's, by mass) and the contact rule
//! from `FUNNEL_RULE`
//! (`anywhere` or `thumb_opposed`; defaults: the job's). `FUNNEL_LOADS` (comma-separated factors)
//! adds a column per factor: clean `strict` with the load scaled by it, for every pre-filtered grasp.

use std::path::PathBuf;
use std::time::Instant;

use hand::HandModel;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim::protocol::ProtocolParams;
use synth::accept::finalize_grasp;
use synth::job::ObjectTask;
use synth::margin::MarginTest;
use synth::{Initializer, JobConfig, Optimizer, SynthHand, SynthJob};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        return Err("usage: funnel <objects dir> <N> <dataset+name>...".into());
    }
    let objects = PathBuf::from(&args[0]);
    let n: usize = args[1].parse()?;
    let model = HandModel::shadowhand()?;
    let hand = SynthHand::new(model.clone())?;
    let knob = |name: &str, default: f64| -> Result<f64, Box<dyn std::error::Error>> {
        Ok(match std::env::var(name) {
            Ok(v) => v.parse()?,
            Err(_) => default,
        })
    };
    let optimizer =
        Optimizer::parse("anneal", knob("FUNNEL_STEPS", 800.0)? as usize).ok_or("optimizer")?;
    let mut config = JobConfig::new(1, optimizer);
    config.weights.fc = knob("FUNNEL_FC", config.weights.fc)?;
    if std::env::var("FUNNEL_WRAP").is_ok() {
        config.heavy = None;
        config.weights.wrap = knob("FUNNEL_WRAP", 0.0)?;
    }
    config.init.contacts = knob("FUNNEL_CONTACTS", config.init.contacts as f64)? as usize;
    config.init.gap_min = knob("FUNNEL_GAP_MIN", config.init.gap_min)?;
    config.init.gap_max = knob("FUNNEL_GAP_MAX", config.init.gap_max)?;
    if let Ok(rule) = std::env::var("FUNNEL_RULE") {
        config.init.contact_rule = serde_json::from_str(&format!("\"{rule}\""))?;
    }
    let cache = std::env::temp_dir().join("gagrasp-funnel-cache");
    let job = SynthJob::new(config.clone(), hand.clone(), &cache, &cache)?;
    let isaac = sim::Evaluator::new(sim::Protocol::Isaac, 60, model.clone())?;
    let strict = sim::Evaluator::new(sim::Protocol::Strict, 60, model.clone())?;
    let margin = MarginTest::new(&model, 60, config.acceptance.margin, sim::Engine::Rapier)?;
    let factors: Vec<f64> = match std::env::var("FUNNEL_LOADS") {
        Ok(v) => v.split(',').map(str::parse).collect::<Result<_, _>>()?,
        Err(_) => Vec::new(),
    };
    let scaled = factors
        .iter()
        .map(|&f| {
            let params = sim::Protocol::Strict.params(60);
            let load = params.load.scaled(f);
            sim::Evaluator::with_params(ProtocolParams { load, ..params }, model.clone())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let acceptance = synth::Acceptance::new(&model, config.acceptance)?;
    let names: Vec<String> = model
        .tree()
        .links()
        .iter()
        .map(|l| l.name.clone())
        .collect();
    let load_columns: String = factors.iter().map(|f| format!("\tclean_x{f}")).collect();
    println!("object\tattempt\topt_s\tisaac_s\tstrict_s\tmargin_s\tfc\tthumb_mm\tfingers\tpre\tisaac\tstrict\tclean\theld{load_columns}");
    for name in &args[2..] {
        let task = ObjectTask {
            name: name.clone(),
            split: "train".into(),
            mesh: sim::job::multidex_mesh_path(&objects, name),
            target: n,
        };
        let prepared = job.prepare(&task)?;
        let energy = job.energy(&prepared);
        let init = Initializer::new(&hand, &prepared.vertices, config.init)?;
        for a in 0..n {
            let mut rng = ChaCha8Rng::seed_from_u64(a as u64);
            let t = Instant::now();
            let opt = optimizer.run(&energy, &init, &mut rng)?;
            let opt_s = t.elapsed().as_secs_f64();
            let grasp = finalize_grasp(&model, &opt.grasp);
            let terms = energy.energy(&grasp, &opt.contacts)?;
            let poses = model.link_poses(&grasp)?;
            let mut per_finger = [f64::INFINITY; 6];
            for p in &model.surface().points {
                let d = prepared.field.sample(poses[p.link].apply(p.local)).distance;
                let link = &names[p.link];
                let f = ["th", "ff", "mf", "rf", "lf", "pa"]
                    .iter()
                    .position(|f| link.starts_with(f))
                    .unwrap_or(5);
                per_finger[f] = per_finger[f].min(d);
            }
            let fingers = per_finger[1..5].iter().filter(|d| **d < 0.005).count();
            let pre = acceptance.prefilter(&terms);
            let (mut ti, mut ts, mut tm) = (0.0, 0.0, 0.0);
            let (mut vi, mut vs, mut vc, mut vh) = (false, false, false, false);
            if pre {
                let t = Instant::now();
                vi = isaac.evaluate_one(&prepared.model, 0, &grasp).success;
                ti = t.elapsed().as_secs_f64();
                let t = Instant::now();
                let r = strict.evaluate_one(&prepared.model, 0, &grasp);
                ts = t.elapsed().as_secs_f64();
                vs = r.success;
                vc = r.success && r.clean;
                if vc {
                    let t = Instant::now();
                    vh = margin.run(&strict, &prepared.model, &grasp).held;
                    tm = t.elapsed().as_secs_f64();
                }
            }
            let loads: String = scaled
                .iter()
                .map(|e| {
                    let clean = pre && {
                        let r = e.evaluate_one(&prepared.model, 0, &grasp);
                        r.success && r.clean
                    };
                    format!("\t{}", clean as u8)
                })
                .collect();
            println!(
                "{name}\t{a}\t{opt_s:.3}\t{ti:.3}\t{ts:.3}\t{tm:.3}\t{:.3}\t{:.1}\t{fingers}\t{}\t{}\t{}\t{}\t{}{loads}",
                terms.fc,
                per_finger[0] * 1000.0,
                pre as u8,
                vi as u8,
                vs as u8,
                vc as u8,
                vh as u8
            );
        }
    }
    Ok(())
}
