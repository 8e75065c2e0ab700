//! Diagnoses the latent space of a trained FFHNet-like cVAE: how far the encoder's posteriors
//! `N(mu, sigma^2)` sit from the prior `N(0, I)` that sampling draws from, and how spread the
//! decoded grasps are when `z` comes from the prior, from the posterior means, or from the
//! Gaussian fitted to the aggregate posterior (`FfhnetLike::fit_latent_prior`, on the whole train
//! split). `--write DIR` saves a copy of the checkpoint with that prior.
//!
//! Spread is the standard deviation of each normalised grasp coordinate over one object's grasps,
//! averaged over coordinates and objects; the data's own spread is the reference.
//!
//! ```sh
//! cargo run --release -p gagrasp --example ffhnet_latent -- \
//!     --checkpoint runs/experiments/ffhnet-f1-s1800-seed0 --data data/synth --objects 8
//! ```

#[global_allocator]
static A: mimalloc::MiMalloc = mimalloc::MiMalloc;

use baselines::{Baseline, FfhnetLike};
use candle_core::{Device, Tensor};
use clap::Parser;
use model::data::{load_selection, DataSelection, SplitPart};
use model::GraspDataset;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

#[derive(Parser)]
struct Args {
    /// FFHNet-like checkpoint directory.
    #[arg(long)]
    checkpoint: PathBuf,
    /// Dataset directory (its train split is encoded).
    #[arg(long)]
    data: PathBuf,
    /// Meshes directory (default DATA/meshes).
    #[arg(long)]
    meshes: Option<PathBuf>,
    /// Objects of the train split used (evenly spaced).
    #[arg(long, default_value_t = 8)]
    objects: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Write the checkpoint with the fitted latent prior into DIR/checkpoint.
    #[arg(long)]
    write: Option<PathBuf>,
}

/// Mean over coordinates of the per-coordinate standard deviation of `rows`.
fn spread(rows: &[Vec<f32>]) -> f64 {
    let n = rows.len() as f64;
    let d = rows.first().map_or(0, Vec::len);
    (0..d)
        .map(|i| {
            let mean = rows.iter().map(|r| f64::from(r[i])).sum::<f64>() / n;
            (rows
                .iter()
                .map(|r| (f64::from(r[i]) - mean).powi(2))
                .sum::<f64>()
                / n)
                .sqrt()
        })
        .sum::<f64>()
        / d.max(1) as f64
}

fn rows(t: &Tensor) -> anyhow::Result<Vec<Vec<f32>>> {
    Ok(t.to_vec2::<f32>()?)
}

fn main() -> anyhow::Result<()> {
    gatr::threads::single_candle_pool();
    let args = Args::parse();
    let hand = hand::HandModel::shadowhand()?;
    let names: Vec<String> = hand.joint_names().iter().map(|s| s.to_string()).collect();
    let Baseline::Ffhnet(mut model) = baselines::checkpoint::load(&args.checkpoint, &names)? else {
        anyhow::bail!(
            "{}: not an FFHNet-like checkpoint",
            args.checkpoint.display()
        );
    };
    let cloud_points = model.net().config().cloud_points;
    let selection = DataSelection {
        part: SplitPart::Train,
        fraction: 1.0,
        max_grasps: None,
    };
    let raw = load_selection(
        &args.data,
        args.meshes.as_deref(),
        &hand,
        cloud_points,
        args.seed,
        &selection,
    )?;
    let dataset = GraspDataset::new(&raw, model.normaliser().clone())?;
    model.fit_latent_prior(&dataset.objects, args.seed)?;
    let model: &FfhnetLike = &model;
    let net = model.net();
    let latent = net.config().latent;
    let prior = model
        .latent_prior()
        .ok_or_else(|| anyhow::anyhow!("no prior after fitting"))?;
    println!("fitted prior: mean {:.3?}", prior.mean);
    println!(
        "fitted prior: diagonal of L {:.3?}",
        (0..latent)
            .map(|i| prior.scale_tril[i][i])
            .collect::<Vec<_>>()
    );
    let step = (dataset.objects.len() / args.objects.max(1)).max(1);
    let picked: Vec<_> = dataset
        .objects
        .iter()
        .step_by(step)
        .take(args.objects)
        .collect();
    let mut rng = <ChaCha8Rng as rand::SeedableRng>::seed_from_u64(args.seed);
    let mut mus: Vec<Vec<f32>> = Vec::new();
    let mut sigma_sum = 0.0;
    let mut kl_sum = 0.0;
    let mut encoded = Vec::new();
    for object in &picked {
        let bps = net.encode(&object.cloud)?;
        let x: Vec<f32> = object.grasps.iter().flatten().copied().collect();
        let x = Tensor::from_vec(
            x,
            (object.grasps.len(), object.grasps[0].len()),
            &Device::Cpu,
        )?;
        let (mu, logvar) = net.encode_grasps(&bps, &x)?;
        kl_sum += baselines::ffhnet::kl_divergence(&mu, &logvar)?
            .sum_all()?
            .to_scalar::<f32>()? as f64;
        sigma_sum += logvar
            .affine(0.5, 0.0)?
            .exp()?
            .sum_all()?
            .to_scalar::<f32>()? as f64
            / latent as f64;
        mus.extend(rows(&mu)?);
        encoded.push((object, bps, mu));
    }
    let n = mus.len() as f64;
    let mean: Vec<f64> = (0..latent)
        .map(|j| mus.iter().map(|m| f64::from(m[j])).sum::<f64>() / n)
        .collect();
    let std: Vec<f64> = (0..latent)
        .map(|j| {
            (mus.iter()
                .map(|m| (f64::from(m[j]) - mean[j]).powi(2))
                .sum::<f64>()
                / n)
                .sqrt()
        })
        .collect();
    let norm_mu = mus
        .iter()
        .map(|m| m.iter().map(|v| f64::from(*v).powi(2)).sum::<f64>().sqrt())
        .sum::<f64>()
        / n;
    println!(
        "{} grasps of {} objects: mean |mu| {norm_mu:.3} (prior: {:.3}), mean sigma {:.3}, mean KL {:.3} nats",
        mus.len(),
        picked.len(),
        (latent as f64).sqrt(),
        sigma_sum / n,
        kl_sum / n
    );
    println!("aggregate posterior: mean {mean:.3?}, std {std:.3?}");
    let (mut data, mut recon, mut standard_spread, mut fitted) = (0.0, 0.0, 0.0, 0.0);
    for (object, bps, mu) in &encoded {
        let b = object.grasps.len();
        let standard: Vec<f32> = (0..b * latent)
            .map(|_| rng.sample(rand_distr::StandardNormal))
            .collect();
        let z_prior = Tensor::from_vec(standard, (b, latent), &Device::Cpu)?;
        let fit: Vec<f32> = (0..b)
            .flat_map(|_| prior.sample(&mut rng))
            .map(|v| v as f32)
            .collect();
        let z_fit = Tensor::from_vec(fit, (b, latent), &Device::Cpu)?;
        data += spread(&object.grasps);
        recon += spread(&rows(&net.decode(bps, mu)?)?);
        standard_spread += spread(&rows(&net.decode(bps, &z_prior)?)?);
        fitted += spread(&rows(&net.decode(bps, &z_fit)?)?);
    }
    let k = encoded.len() as f64;
    println!(
        "decoded spread (normalised units): data {:.3}, posterior means {:.3}, prior N(0, I) {:.3}, fitted prior {:.3}",
        data / k,
        recon / k,
        standard_spread / k,
        fitted / k
    );
    if let Some(out) = &args.write {
        let (_, mut meta) = baselines::checkpoint::read_meta(&args.checkpoint)?;
        meta.latent_prior = Some(prior.clone());
        let weights: Vec<(String, Tensor)> = model
            .params()
            .iter()
            .map(|(n, v)| (n.clone(), v.as_tensor().clone()))
            .collect();
        let dir = baselines::checkpoint::save(out, &meta, &weights)?;
        println!("wrote {}", dir.display());
    }
    Ok(())
}
