//! How often a neighbour of a kept grasp is accepted: for each object, the first `P` grasps a
//! dataset kept for it, `K` neighbours of each ([`synth::NeighbourSearch`]), each pre-filtered and
//! judged by the job's acceptance, and how many of the accepted ones are near-duplicates of their
//! parent.
//!
//! `cargo run --release -p synth --example neighbours -- <objects dir> <grasps.json> <K> <dataset+name>...`
//! with the parents per object from `NB_PARENTS` (default 16) and the search's turn (degrees),
//! shift (m), joint sigma (rad) and polish steps from `NB_TURN_DEG`, `NB_SHIFT`, `NB_JOINT`,
//! `NB_STEPS` (defaults: the job's).

use std::path::PathBuf;

use hand::io::GraspFile;
use hand::HandModel;
use synth::accept::{finalize_grasp, near_duplicate};
use synth::job::{attempt_rng, ObjectTask};
use synth::{JobConfig, NeighbourSearch, Optimizer, SynthHand, SynthJob};

fn knob(name: &str, default: f64) -> Result<f64, Box<dyn std::error::Error>> {
    Ok(match std::env::var(name) {
        Ok(v) => v.parse()?,
        Err(_) => default,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 4 {
        return Err("usage: neighbours <objects dir> <grasps.json> <K> <dataset+name>...".into());
    }
    let objects = PathBuf::from(&args[0]);
    let file = GraspFile::read(PathBuf::from(&args[1]))?;
    let kids: usize = args[2].parse()?;
    let model = HandModel::shadowhand()?;
    let hand = SynthHand::new(model.clone())?;
    let config = JobConfig::new(0, Optimizer::parse("anneal", 1600).ok_or("optimizer")?);
    let defaults = NeighbourSearch::default();
    let search = NeighbourSearch {
        turn_deg: knob("NB_TURN_DEG", defaults.turn_deg)?,
        shift_m: knob("NB_SHIFT", defaults.shift_m)?,
        joint_sigma: knob("NB_JOINT", defaults.joint_sigma)?,
        steps: knob("NB_STEPS", defaults.steps as f64)? as usize,
        ..defaults
    };
    let parents_per_object = knob("NB_PARENTS", 16.0)? as usize;
    let cache = std::env::temp_dir().join("gagrasp-funnel-cache");
    let job = SynthJob::new(config.clone(), hand.clone(), &cache, &cache)?;
    let acceptance = synth::Acceptance::new(&model, config.acceptance.clone())?;
    println!("object\tparents\tattempts\tprefiltered\taccepted\tduplicates_of_parent");
    for name in &args[3..] {
        let task = ObjectTask {
            name: name.clone(),
            split: "train".into(),
            mesh: sim::job::multidex_mesh_path(&objects, name),
            target: 1,
        };
        let prepared = job.prepare(&task)?;
        let energy = job.energy(&prepared);
        let centre = prepared.model.frame().centre_of_mass();
        let parents: Vec<&[f64]> = file
            .grasps
            .iter()
            .zip(&file.objects)
            .filter(|(_, o)| *o == name)
            .map(|(g, _)| g.as_slice())
            .take(parents_per_object)
            .collect();
        let (mut attempts, mut pre, mut accepted, mut duplicates) = (0, 0, 0, 0);
        for (p, parent) in parents.iter().enumerate() {
            for k in 0..kids {
                let mut rng = attempt_rng(config.seed, name, p, k);
                let opt = search.neighbour(&energy, &config.init, parent, centre, &mut rng)?;
                let grasp = finalize_grasp(&model, &opt.grasp);
                attempts += 1;
                if !acceptance.prefilter(&energy.energy(&grasp, &opt.contacts)?) {
                    continue;
                }
                pre += 1;
                if acceptance.judge(&prepared.model, &grasp).accepted() {
                    accepted += 1;
                    duplicates += near_duplicate(&model, parent, &grasp, &config.dedup) as usize;
                }
            }
        }
        println!(
            "{name}\t{}\t{attempts}\t{pre}\t{accepted}\t{duplicates}",
            parents.len()
        );
    }
    Ok(())
}
