//! `gagrasp experiment NAME`: one experiment, reproducible from its seed.

use crate::error::{ExperimentError, Result};
use crate::models::{ModelKind, ModelStore};
use crate::run::{load_objects, run, Experiment, Setup};
use crate::score::Scoring;
use hand::HandModel;
use model::cli::ModelSize;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Arguments of `gagrasp experiment`.
#[derive(Clone, Debug, clap::Args)]
pub struct ExperimentArgs {
    /// The experiment.
    #[arg(value_enum)]
    pub experiment: Experiment,
    /// The synthesised dataset (its manifest gives the train/test split).
    #[arg(long, default_value = "data/synth")]
    pub data: PathBuf,
    /// Object meshes (MultiDex layout); default: the shared MultiDex objects.
    #[arg(long)]
    pub meshes: Option<PathBuf>,
    /// Where reports and plots go.
    #[arg(long, default_value = "docs/results")]
    pub out: PathBuf,
    /// Where models trained by experiments are kept (re-used by later runs).
    #[arg(long, default_value = "runs/experiments")]
    pub runs: PathBuf,
    /// The score ledger: every score computed, kept for later runs (committed with the reports,
    /// so a fresh clone rebuilds them without training again).
    #[arg(long, default_value = "docs/results/scores")]
    pub scores: PathBuf,
    /// The GAGrasp checkpoint trained on all the data (default: the shipped one).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Models, comma-separated: gagrasp, scenediffuser, scenediffuser-matched, ffhnet,
    /// ffhnet-canonical, and the object-agnostic control training-grasps (grasps of random
    /// training objects, placed at the object's centroid).
    #[arg(
        long,
        default_value = "gagrasp,scenediffuser-matched,ffhnet,training-grasps"
    )]
    pub models: String,
    /// Grasps sampled per object.
    #[arg(long, default_value_t = 64)]
    pub n: usize,
    /// Score on at most this many objects of the split (evenly spaced by name).
    #[arg(long)]
    pub objects: Option<usize>,
    /// The split scored on.
    #[arg(long, default_value = "test")]
    pub split: String,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Updates for every model an experiment trains.
    #[arg(long, default_value_t = 300)]
    pub steps: usize,
    /// Size of the GAGrasp models an experiment trains.
    #[arg(long, value_enum, default_value_t = ModelSize::Small)]
    pub size: ModelSize,
    /// Training-set fractions of `data-efficiency`, comma-separated.
    #[arg(long, default_value = "0.05,0.1,0.25,0.5,1")]
    pub fractions: String,
    /// Object scale factors of `object-size`, comma-separated (1: as they are).
    #[arg(long, default_value = "1")]
    pub scales: String,
    /// Guidance weights of `lambda-sweep`, comma-separated.
    #[arg(long, default_value = "0,0.3,1,3,10")]
    pub lambdas: String,
    /// Guidance weight of `refinement`.
    #[arg(long, default_value_t = 1.0)]
    pub lambda: f64,
    /// Guided denoising steps (the last K of 100).
    #[arg(long, default_value_t = 20)]
    pub guidance_last: usize,
    /// Clip of each guidance step (normalised units; see `gagrasp sample --guidance-clip`).
    #[arg(long, default_value_t = model::DEFAULT_GUIDANCE_CLIP)]
    pub guidance_clip: f64,
    /// Weight of a penetration term added to the guidance loss (see `gagrasp sample
    /// --guidance-penetration`; 0: the paper's L_phys).
    #[arg(long, default_value_t = 0.0)]
    pub guidance_penetration: f64,
    /// Sample the diffusion models with DDIM on N steps instead of ancestral sampling.
    #[arg(long, value_name = "N")]
    pub ddim: Option<usize>,
    /// DDIM's eta in [0, 1] (0: deterministic); only with --ddim.
    #[arg(long, default_value_t = 0.0, requires = "ddim")]
    pub eta: f64,
    /// Where guidance takes the physics gradient: the step's mean or the clean estimate x0.
    #[arg(long, value_enum, default_value_t = model::GuidePoint::Mean)]
    pub guide_at: model::GuidePoint,
    /// Steps of standalone `refine` after sampling, in `refinement`.
    #[arg(long, default_value_t = 100)]
    pub refine_iters: usize,
    /// Never train: build the report from the score ledger and the models already trained.
    /// `data-efficiency` lists the models it lacks as pending; the other experiments stop with an
    /// error naming the first one.
    #[arg(long)]
    pub no_train: bool,
    /// Internal: measure one model for `params` and print JSON.
    #[arg(long, hide = true)]
    pub probe: Option<String>,
}

fn list<T>(text: &str, what: &str, parse: impl Fn(&str) -> Option<T>) -> Result<Vec<T>> {
    text.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            parse(s).ok_or_else(|| ExperimentError::Input(format!("--{what}: {s:?} is not valid")))
        })
        .collect()
}

/// The command line that reproduces `a`.
fn command_line(a: &ExperimentArgs) -> String {
    format!(
        "gagrasp experiment {} --data {} --models {} --n {} --split {}{} --seed {} --steps {} --size {:?} --fractions {} --lambdas {} --lambda {} --guidance-last {} --guidance-clip {} --refine-iters {}{}{}{}{}",
        a.experiment.name(),
        a.data.display(),
        a.models,
        a.n,
        a.split,
        a.objects.map_or(String::new(), |k| format!(" --objects {k}")),
        a.seed,
        a.steps,
        a.size,
        a.fractions,
        a.lambdas,
        a.lambda,
        a.guidance_last,
        a.guidance_clip,
        a.refine_iters,
        if a.scales.trim() == "1" {
            String::new()
        } else {
            format!(" --scales {}", a.scales)
        },
        a.ddim
            .map_or(String::new(), |k| format!(" --ddim {k} --eta {}", a.eta)),
        if a.guide_at == model::GuidePoint::Mean {
            ""
        } else {
            " --guide-at x0"
        },
        if a.guidance_penetration > 0.0 {
            format!(" --guidance-penetration {}", a.guidance_penetration)
        } else {
            String::new()
        }
    )
    .to_lowercase()
        + &a
            .checkpoint
            .as_ref()
            .map_or(String::new(), |c| format!(" --checkpoint {}", c.display()))
}

/// Runs `gagrasp experiment`; `shipped` is the default GAGrasp checkpoint. Returns the report's
/// path, or `None` after a probe (which prints its JSON).
pub fn run_experiment(args: &ExperimentArgs, shipped: &Path) -> Result<Option<PathBuf>> {
    let meshes = match &args.meshes {
        Some(m) => m.clone(),
        None => geom::shared_data_dir()
            .map(|d| d.join("multidex").join("objects"))
            .ok_or_else(|| {
                ExperimentError::Input(
                    "no --meshes and no shared data directory (set GAGRASP_SHARED)".into(),
                )
            })?,
    };
    if args.n == 0 || args.steps == 0 {
        return Err(ExperimentError::Input(
            "--n and --steps must be at least 1".into(),
        ));
    }
    model::cli::guidance_loss(args.guidance_penetration)?;
    if !(args.guidance_clip > 0.0 && args.guidance_clip.is_finite()) {
        return Err(ExperimentError::Input(format!(
            "--guidance-clip {} must be a positive number",
            args.guidance_clip
        )));
    }
    let hand = Arc::new(HandModel::shadowhand()?);
    let store = ModelStore {
        data: args.data.clone(),
        meshes: meshes.clone(),
        runs: args.runs.clone(),
        gagrasp_checkpoint: args
            .checkpoint
            .clone()
            .unwrap_or_else(|| shipped.to_path_buf()),
        seed: args.seed,
        steps: args.steps,
        gagrasp_size: args.size,
    };
    if let Some(name) = &args.probe {
        let probe = crate::probe::run_probe(ModelKind::parse(name)?, &store, &hand)?;
        println!(
            "{}",
            serde_json::to_string(&probe).map_err(|e| ExperimentError::Input(e.to_string()))?
        );
        return Ok(None);
    }
    let models = args
        .models
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(ModelKind::parse)
        .collect::<Result<Vec<_>>>()?;
    let fractions = list(&args.fractions, "fractions", |s| {
        s.parse::<f64>().ok().filter(|f| *f > 0.0 && *f <= 1.0)
    })?;
    let scales = list(&args.scales, "scales", |s| {
        s.parse::<f64>().ok().filter(|f| *f > 0.0 && f.is_finite())
    })?;
    let lambdas = list(&args.lambdas, "lambdas", |s| {
        s.parse::<f64>().ok().filter(|l| *l >= 0.0 && l.is_finite())
    })?;
    let objects = if args.experiment == Experiment::Params {
        Vec::new()
    } else {
        load_objects(&args.data, &meshes, &args.split, args.objects, &args.runs)?
    };
    let setup = Setup {
        store,
        models,
        objects,
        scoring: Scoring {
            guidance_last: args.guidance_last,
            guidance_clip: args.guidance_clip,
            guidance_penetration: args.guidance_penetration,
            method: args.ddim.map_or(model::SamplingMethod::Ancestral, |steps| {
                model::SamplingMethod::Ddim {
                    steps,
                    eta: args.eta,
                }
            }),
            guide_at: args.guide_at,
            ..Scoring::new(args.n, args.seed)
        },
        fractions,
        lambdas,
        scales,
        ledger: crate::ledger::Ledger {
            dir: args.scores.clone(),
        },
        no_train: args.no_train,
        lambda: args.lambda,
        refine_iters: args.refine_iters,
        out: args.out.clone(),
        command: command_line(args),
        hand,
    };
    Ok(Some(run(args.experiment, &setup)?))
}
