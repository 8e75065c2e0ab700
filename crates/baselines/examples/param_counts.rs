//! Parameter counts of every model of the comparison, measured by building each network:
//! GAGrasp's default and small sizes and every baseline preset.
//!
//! `cargo run --release -p baselines --example param_counts`

use baselines::{Baseline, GagraspGenerator, GraspGenerator, Preset};
use model::{GraspNormaliser, ModelConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    gatr::threads::single_candle_pool();
    let hand = hand::HandModel::shadowhand()?;
    // the counts do not depend on the length scale
    let norm = GraspNormaliser::new(0.1, hand.limits())?;
    println!("| model | parameters |");
    println!("|---|---:|");
    for (name, cfg) in [
        ("gagrasp (default)", ModelConfig::default()),
        ("gagrasp (small)", ModelConfig::small()),
    ] {
        let g = GagraspGenerator::untrained(name, &cfg, &norm, None, 0)?;
        println!("| {name} | {} |", g.parameter_count());
    }
    for preset in Preset::ALL {
        let b = Baseline::from_preset(preset, &norm, 0)?;
        println!("| {} | {} |", b.name(), b.parameter_count());
    }
    Ok(())
}
