//! Polishes a grasp file on one object mesh with the synthesis energy and writes the result, for
//! measuring the polish's settings.
//!
//! `cargo run --release -p synth --example polish_file -- <grasps in> <mesh> <grasps out> [steps] [step size] [temperature] [SDF resolution]`

use std::path::Path;
use std::time::Instant;

use geom::load_mesh;
use hand::io::{read_grasp_file, write_grasp_file};
use hand::{GraspSet, HandModel};
use synth::{polish_set, PolishConfig, PolishTarget, SynthHand};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        return Err(
            "usage: polish_file <grasps in> <mesh> <grasps out> [steps] [step] [temp] [res]".into(),
        );
    }
    let mut config = PolishConfig::default();
    if let Some(v) = args.get(3) {
        config.steps = v.parse()?;
    }
    if let Some(v) = args.get(4) {
        config.step_size = v.parse()?;
    }
    if let Some(v) = args.get(5) {
        config.start_temperature = v.parse()?;
    }
    if let Some(v) = args.get(6) {
        config.sdf_resolution = v.parse()?;
    }
    let model = HandModel::shadowhand()?;
    let hand = SynthHand::new(model.clone())?;
    let file = read_grasp_file(Path::new(&args[0]), &model)?;
    let mesh = load_mesh(&args[1])?;
    let t = Instant::now();
    let target = PolishTarget::new(&mesh, &config)?;
    let prep = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let grasps = GraspSet::from_rows(model.dof(), &file.grasps)?;
    let polished = polish_set(&hand, &target, &grasps, &config, 0)?;
    eprintln!(
        "polished {} grasps: SDF {prep:.2} s, descent {:.2} s",
        polished.len(),
        t.elapsed().as_secs_f64()
    );
    write_grasp_file(Path::new(&args[2]), &model, &polished, &file.objects)?;
    Ok(())
}
