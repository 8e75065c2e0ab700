//! How precise a trained denoiser's one-step clean estimate is, step by step.
//!
//! For objects of a split, each grasp is noised to `x_t = sqrt(abar_t) x_0 + sqrt(1 - abar_t) eps`
//! and the network's `x0_hat = (x_t - sqrt(1 - abar_t) eps_theta) / sqrt(abar_t)` is compared with
//! `x_0`: the error of the hand's reference point (mm), the mean joint error (rad), and the deepest
//! hand point inside the object at `x0_hat` (mm, the clean-grasp loss's SDF). A sampler's last
//! steps can move a grasp by about the noise level `sqrt(1 - abar_t) s`, so the step where the
//! estimate's error exceeds the noise left is where a sample's imprecision is fixed.
//!
//! `cargo run --release -p gagrasp --example x0_precision -- --checkpoint checkpoints/gagrasp
//! --data data/synth`

#[global_allocator]
static A: mimalloc::MiMalloc = mimalloc::MiMalloc;

use anyhow::{bail, Context};
use clap::Parser;
use model::clean_loss::{CleanGraspLoss, CleanLossConfig};
use model::data::{find_mesh, load_selection, DataSelection, SplitPart};
use model::{Checkpoint, GraspDataset};
use rand::SeedableRng;
use rand_distr::Distribution;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Parser)]
struct Args {
    /// A checkpoint directory or a training output directory.
    #[arg(long)]
    checkpoint: PathBuf,
    /// The dataset directory.
    #[arg(long, default_value = "data/synth")]
    data: PathBuf,
    /// The MultiDex object meshes.
    #[arg(long, default_value = "../shared/data/multidex/objects")]
    meshes: PathBuf,
    /// `train` or `test`.
    #[arg(long, default_value = "train")]
    split: String,
    /// Objects measured (the first ones of the split).
    #[arg(long, default_value_t = 8)]
    objects: usize,
    /// Grasps per object.
    #[arg(long, default_value_t = 32)]
    grasps: usize,
    /// Diffusion steps measured, comma-separated.
    #[arg(long, default_value = "0,2,8,18,32,50,73,99")]
    steps: String,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let part = match args.split.as_str() {
        "train" => SplitPart::Train,
        "test" => SplitPart::Test,
        other => bail!("--split {other:?}: expected train or test"),
    };
    let steps: Vec<usize> = args
        .steps
        .split(',')
        .map(|s| {
            s.trim()
                .parse()
                .with_context(|| format!("--steps: {s:?} is not a step"))
        })
        .collect::<anyhow::Result<_>>()?;
    if args.objects == 0 || args.grasps == 0 {
        bail!("need --objects >= 1 and --grasps >= 1");
    }
    let ckpt = Checkpoint::open(&args.checkpoint)?;
    let hand = Arc::new(hand::HandModel::shadowhand()?);
    let net = model::pipeline::load_denoiser(&ckpt, hand.clone())?;
    let ddpm = ckpt.meta.model.diffusion.ddpm()?;
    if let Some(&t) = steps.iter().find(|&&t| t >= ddpm.steps()) {
        bail!("--steps: {t} is not below T = {}", ddpm.steps());
    }
    let selection = DataSelection {
        part,
        ..DataSelection::default()
    };
    let mut raw = load_selection(
        &args.data,
        Some(&args.meshes),
        &hand,
        ckpt.meta.model.cloud_points,
        0,
        &selection,
    )?;
    raw.truncate(args.objects);
    raw.iter_mut().for_each(|o| o.grasps.truncate(args.grasps));
    let norm = ckpt.meta.normaliser.clone();
    let data = GraspDataset::new(&raw, norm.clone())?;
    let meshes = data
        .objects
        .iter()
        .map(|o| Ok(geom::load_mesh(find_mesh(&args.meshes, &o.name)?)?))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let surfaces = CleanGraspLoss::new(CleanLossConfig::new(1.0), &hand, &meshes)?;
    println!(
        "{}: {} {} objects x {} grasps, EMA weights; means over the grasps",
        ckpt.dir.display(),
        data.objects.len(),
        args.split,
        args.grasps
    );
    println!("t\tnoise (mm)\treference error (mm)\tjoint error (rad)\tx0_hat depth (mm)\tdata depth (mm)");
    let s = norm.length_scale;
    let d = 9 + norm.joints();
    // the deepest hand point inside the object of each grasp in `x` (flat, normalised), summed (mm)
    let depth_sum = |object: usize, centroid: [f64; 3], x: &[f32]| -> anyhow::Result<f64> {
        let mut sum = 0.0;
        for g in x.chunks(d) {
            let terms = surfaces.energy_terms(object, &norm.denormalise(g, centroid))?;
            sum += terms.map_or(0.0, |t| 1e3 * t.max_penetration);
        }
        Ok(sum)
    };
    let mut data_depth = 0.0;
    for (k, o) in data.objects.iter().enumerate() {
        let x0: Vec<f32> = o.grasps.iter().flatten().copied().collect();
        data_depth += depth_sum(k, o.centroid, &x0)?;
    }
    let n = data.len() as f64;
    let data_depth = data_depth / n;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for &t in &steps {
        let ab = ddpm.schedule().alpha_bar(t);
        let (mut reference, mut joints, mut depth) = (0.0, 0.0, 0.0);
        for (k, o) in data.objects.iter().enumerate() {
            let x0: Vec<f32> = o.grasps.iter().flatten().copied().collect();
            let eps: Vec<f32> = (0..x0.len())
                .map(|_| rand_distr::StandardNormal.sample(&mut rng))
                .collect();
            let xt = ddpm.q_sample(&x0, t, &eps);
            let ts = vec![t; o.grasps.len()];
            let tokens = net.encode(&o.cloud)?;
            let pred = net
                .predict_noise(&tokens, &xt, &ts)?
                .flatten_all()?
                .to_vec1::<f32>()?;
            let x0_hat = ddpm.predict_x0(&xt, t, &pred);
            for (a, b) in x0_hat.chunks(d).zip(x0.chunks(d)) {
                let e: f64 = (0..3).map(|i| f64::from(a[i] - b[i]).powi(2)).sum();
                reference += 1e3 * s * e.sqrt();
                let q = norm.denormalise_centred(a);
                let q0 = norm.denormalise_centred(b);
                joints += q[9..]
                    .iter()
                    .zip(&q0[9..])
                    .map(|(u, v)| (u - v).abs())
                    .sum::<f64>()
                    / (d - 9) as f64;
            }
            depth += depth_sum(k, o.centroid, &x0_hat)?;
        }
        println!(
            "{t}\t{:.2}\t{:.2}\t{:.4}\t{:.2}\t{data_depth:.2}",
            1e3 * s * (1.0 - ab).sqrt(),
            reference / n,
            joints / n,
            depth / n,
        );
    }
    Ok(())
}
