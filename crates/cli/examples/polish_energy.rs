//! Polishes a grasp file on one object as `gagrasp sample` does and prints each grasp's final
//! synthesis energy terms as CSV (row `i` is grasp `i` of the polished file written), so that
//! they can be set against the evaluator's per-grasp verdicts (`gagrasp eval --json`): how well
//! the energy ranks the grasps that hold is what `--polish-oversample` relies on.
//!
//! `cargo run --release -p gagrasp --example polish_energy -- <grasps in> <mesh> <grasps out>
//! [steps] [start temperature]`

use anyhow::{bail, Context};
use geom::load_mesh;
use hand::io::{read_grasp_file, write_grasp_file};
use hand::{GraspSet, HandModel};
use std::path::Path;
use synth::{polish_all, PolishConfig, PolishTarget, SynthHand};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        bail!("usage: polish_energy <grasps in> <mesh> <grasps out> [steps] [start temperature]");
    }
    let mut config = PolishConfig::default();
    if let Some(v) = args.get(3) {
        config.steps = v.parse().with_context(|| format!("steps: {v:?}"))?;
    }
    if let Some(v) = args.get(4) {
        config.start_temperature = v.parse().with_context(|| format!("temperature: {v:?}"))?;
    }
    let model = HandModel::shadowhand()?;
    let hand = SynthHand::new(model.clone())?;
    let file = read_grasp_file(Path::new(&args[0]), &model)?;
    let mesh = load_mesh(&args[1])?;
    let target = PolishTarget::new(&mesh, &config)?;
    let grasps = GraspSet::from_rows(model.dof(), &file.grasps)?;
    let polished = polish_all(&hand, &target, &grasps, &config, 0)?;
    let rows: Vec<Vec<f64>> = polished
        .iter()
        .map(|r| synth::accept::finalize_grasp(&model, &r.grasp))
        .collect();
    write_grasp_file(
        Path::new(&args[2]),
        &model,
        &GraspSet::from_rows(model.dof(), &rows)?,
        &file.objects,
    )?;
    println!("grasp,total,fc,dis,pen,spen,joints,max_penetration_m,max_contact_distance_m");
    for (i, r) in polished.iter().enumerate() {
        let t = r.terms;
        println!(
            "{i},{},{},{},{},{},{},{},{}",
            t.total,
            t.fc,
            t.dis,
            t.pen,
            t.spen,
            t.joints,
            t.max_penetration,
            t.max_contact_distance
        );
    }
    Ok(())
}
