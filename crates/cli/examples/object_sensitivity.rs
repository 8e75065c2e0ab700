//! How much a trained denoiser's noise prediction depends on the object it is told about.
//!
//! For objects of a split, `x_t = sqrt(abar_t) x_0 + sqrt(1 - abar_t) eps` is drawn from each
//! object's own grasps, and `E |eps_theta(x_t, O, t) - eps|^2` (per component) is measured with
//! `O` the grasp's own cloud, the next object's cloud, and its own cloud scaled about the
//! centroid by `--scale`. A network that uses the object predicts best with its own cloud; one
//! that ignores it scores the three alike.
//!
//! `cargo run --release -p gagrasp --example object_sensitivity -- --checkpoint checkpoints/gagrasp`
//! (`--raw` measures the raw weights of `train_state.safetensors` instead of the EMA ones).

#[global_allocator]
static A: mimalloc::MiMalloc = mimalloc::MiMalloc;

use anyhow::{bail, Context};
use candle_core::DType;
use clap::Parser;
use model::data::{load_selection, DataSelection, SplitPart};
use model::{Checkpoint, GraspDataset, GraspDenoiser, ObjectTokens};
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
    #[arg(long, default_value_t = 6)]
    objects: usize,
    /// Grasps per object.
    #[arg(long, default_value_t = 32)]
    grasps: usize,
    /// Scale factor of the "same object, other size" cloud.
    #[arg(long, default_value_t = 0.5)]
    scale: f32,
    /// Measure the raw weights instead of the EMA ones.
    #[arg(long)]
    raw: bool,
    /// Diffusion steps measured, comma-separated.
    #[arg(long, default_value = "2,10,30,60,90")]
    steps: String,
}

/// The checkpoint's network with its EMA weights, or with the raw ones of the training state.
fn load_network(
    args: &Args,
    ckpt: &Checkpoint,
    hand: Arc<hand::HandModel>,
) -> anyhow::Result<GraspDenoiser> {
    let (net, params) = model::pipeline::checkpoint_network(ckpt, hand)?;
    if args.raw {
        let file = model::checkpoint::STATE_FILE;
        let mut state = ckpt.tensors(file)?;
        let values = ckpt.take(file, &mut state, "param.", &params, DType::F32)?;
        for ((_, p), v) in params.iter().zip(values) {
            p.set(&v)?;
        }
    } else {
        ckpt.load_model(&params, DType::F32)?;
    }
    Ok(net)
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
    if args.objects < 2 || args.grasps == 0 || args.scale.is_nan() || args.scale <= 0.0 {
        bail!("need --objects >= 2, --grasps >= 1 and --scale > 0");
    }
    let ckpt = Checkpoint::open(&args.checkpoint)?;
    let hand = Arc::new(hand::HandModel::shadowhand()?);
    let net = load_network(&args, &ckpt, hand.clone())?;
    let ddpm = ckpt.meta.model.diffusion.ddpm()?;
    if let Some(&t) = steps.iter().find(|&&t| t >= ddpm.steps()) {
        bail!("--steps: {t} is not below T = {}", ddpm.steps());
    }
    let selection = DataSelection {
        part,
        fraction: 1.0,
        max_grasps: None,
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
    let data = GraspDataset::new(&raw, ckpt.meta.normaliser.clone())?;
    let own: Vec<ObjectTokens> = data
        .objects
        .iter()
        .map(|o| net.encode(&o.cloud))
        .collect::<model::Result<_>>()?;
    let scaled: Vec<ObjectTokens> = data
        .objects
        .iter()
        .map(|o| {
            let cloud: Vec<[f32; 3]> = o.cloud.iter().map(|p| p.map(|c| c * args.scale)).collect();
            net.encode(&cloud)
        })
        .collect::<model::Result<_>>()?;
    println!(
        "{} ({} weights), {} {} objects x {} grasps: per-component noise MSE",
        ckpt.dir.display(),
        if args.raw { "raw" } else { "EMA" },
        data.objects.len(),
        args.split,
        args.grasps
    );
    println!("t\town object\tnext object\town x{}", args.scale);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for &t in &steps {
        let mut sums = [0.0f64; 3];
        for (k, o) in data.objects.iter().enumerate() {
            let x0: Vec<f32> = o.grasps.iter().flatten().copied().collect();
            let eps: Vec<f32> = (0..x0.len())
                .map(|_| rand_distr::StandardNormal.sample(&mut rng))
                .collect();
            let xt = ddpm.q_sample(&x0, t, &eps);
            let ts = vec![t; o.grasps.len()];
            let others = [&own[k], &own[(k + 1) % own.len()], &scaled[k]];
            for (sum, tokens) in sums.iter_mut().zip(others) {
                let p = net
                    .predict_noise(tokens, &xt, &ts)?
                    .flatten_all()?
                    .to_vec1::<f32>()?;
                *sum += p
                    .iter()
                    .zip(&eps)
                    .map(|(a, b)| f64::from(a - b).powi(2))
                    .sum::<f64>()
                    / p.len() as f64;
            }
        }
        let n = data.objects.len() as f64;
        println!(
            "{t}\t{:.4}\t{:.4}\t{:.4}",
            sums[0] / n,
            sums[1] / n,
            sums[2] / n
        );
    }
    Ok(())
}
