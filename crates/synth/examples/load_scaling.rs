//! How much load the synthesised grasps of an object can take: `N` attempts (the job's default
//! configuration, 1,600 annealing steps), each pre-filtered grasp simulated under `strict` with its
//! load scaled by each factor, the share holding clean per factor. A grasp that fails at a tenth of
//! the object's weight does not lack strength but stiffness: the `strict` squeeze saturates every
//! finger drive that touches the object, so the fingers press with constant torques and only the
//! palm (the wrist's unsaturated drives) and the contact geometry can answer a load.
//!
//! `cargo run --release -p synth --example load_scaling -- <objects dir> <N> <dataset+name>...`
//! (factors from `LOAD_FACTORS`, comma-separated; default `0,0.1,0.3,1`).

use std::path::PathBuf;

use hand::HandModel;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim::protocol::{Load, ProtocolParams};
use synth::accept::finalize_grasp;
use synth::job::ObjectTask;
use synth::{GraspEnergy, Initializer, JobConfig, Optimizer, SynthHand, SynthJob};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        return Err("usage: load_scaling <objects dir> <N> <dataset+name>...".into());
    }
    let objects = PathBuf::from(&args[0]);
    let n: usize = args[1].parse()?;
    let factors: Vec<f64> = std::env::var("LOAD_FACTORS")
        .unwrap_or_else(|_| "0,0.1,0.3,1".into())
        .split(',')
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    let model = HandModel::shadowhand()?;
    let hand = SynthHand::new(model.clone())?;
    let optimizer = Optimizer::parse("anneal", 1600).ok_or("optimizer")?;
    let config = JobConfig::new(1, optimizer);
    let cache = std::env::temp_dir().join("gagrasp-funnel-cache");
    let job = SynthJob::new(config.clone(), hand.clone(), &cache, &cache)?;
    let acceptance = synth::Acceptance::new(&model, config.acceptance.clone())?;
    let evaluators = factors
        .iter()
        .map(|&f| {
            let params = sim::Protocol::Strict.params(config.acceptance.push_steps);
            let load = match params.load {
                Load::Acceleration(a) => Load::Acceleration(a * f),
                Load::ForcePerVolume(v) => Load::ForcePerVolume(v * f),
            };
            sim::Evaluator::with_params(ProtocolParams { load, ..params }, model.clone())
        })
        .collect::<Result<Vec<_>, _>>()?;
    println!("object\tprefiltered\tload factor\tclean strict");
    for name in &args[2..] {
        let task = ObjectTask {
            name: name.clone(),
            split: "train".into(),
            mesh: sim::job::multidex_mesh_path(&objects, name),
            target: n,
        };
        let prepared = job.prepare(&task)?;
        let energy = GraspEnergy {
            hand: &hand,
            field: &prepared.field,
            object_points: &prepared.surface,
            weights: config.weights,
        };
        let init = Initializer::new(&hand, &prepared.vertices, config.init)?;
        let mut held = vec![0usize; factors.len()];
        let mut prefiltered = 0;
        for a in 0..n {
            let mut rng = ChaCha8Rng::seed_from_u64(a as u64);
            let opt = optimizer.run(&energy, &init, &mut rng)?;
            let grasp = finalize_grasp(&model, &opt.grasp);
            if !acceptance.prefilter(&energy.energy(&grasp, &opt.contacts)?) {
                continue;
            }
            prefiltered += 1;
            for (count, evaluator) in held.iter_mut().zip(&evaluators) {
                let r = evaluator.evaluate_one(&prepared.model, 0, &grasp);
                *count += (r.success && r.clean) as usize;
            }
        }
        for (f, count) in factors.iter().zip(&held) {
            println!("{name}\t{prefiltered}\t{f}\t{count}");
        }
    }
    Ok(())
}
