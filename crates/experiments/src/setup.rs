//! An experiment job (`gagrasp experiment NAME`): its settings checked and turned into a
//! [`Setup`], run, reproducible from its seed.

use crate::error::{ExperimentError, Result};
use crate::models::{ModelKind, ModelStore};
use crate::probe::Probe;
use crate::run::{load_objects, run, Experiment, Hooks, Setup};
use crate::score::Scoring;
use hand::HandModel;
use model::{ModelSize, SamplerOptions, SamplingMethod};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// An experiment job (`gagrasp experiment`).
#[derive(Clone, Debug, PartialEq)]
pub struct ExperimentJob {
    /// The experiment.
    pub experiment: Experiment,
    /// The synthesised dataset (its manifest gives the train/test split).
    pub data: PathBuf,
    /// Object meshes (MultiDex layout); default: the shared MultiDex objects.
    pub meshes: Option<PathBuf>,
    /// Where reports and plots go.
    pub out: PathBuf,
    /// Where models trained by experiments are kept (re-used by later runs).
    pub runs: PathBuf,
    /// The score ledger: every score computed, kept for later runs (committed with the reports,
    /// so a fresh clone rebuilds them without training again).
    pub scores: PathBuf,
    /// The GAGrasp checkpoint trained on all the data (default: the shipped one).
    pub checkpoint: Option<PathBuf>,
    /// Models, comma-separated: gagrasp, scenediffuser, scenediffuser-matched, ffhnet,
    /// ffhnet-canonical, and the object-agnostic control training-grasps (grasps of random
    /// training objects, placed at the object's centroid).
    pub models: String,
    /// Score on at most this many objects of the split (evenly spaced by name).
    pub objects: Option<usize>,
    /// The split scored on.
    pub split: String,
    /// How every score samples (its seed also seeds the models experiments train); the guidance
    /// weight applies to the scores that are not an experiment's own lambda.
    pub sampling: SamplerOptions,
    /// Updates for every model an experiment trains.
    pub steps: usize,
    /// Size of the GAGrasp models an experiment trains.
    pub size: ModelSize,
    /// Training-set fractions of `data-efficiency`, comma-separated.
    pub fractions: String,
    /// Object scale factors of `object-size`, comma-separated (1: as they are).
    pub scales: String,
    /// Guidance weights of `lambda-sweep`, comma-separated.
    pub lambdas: String,
    /// Guidance weight of `refinement`.
    pub lambda: f64,
    /// Steps of standalone `refine` after sampling, in `refinement`.
    pub refine_iters: usize,
    /// Steps of the post-sampling polish (`gagrasp sample`'s) in `refinement` (0: no such row).
    pub polish_steps: usize,
    /// Grasps drawn and polished per grasp scored in that row, the lowest-energy ones scored.
    pub polish_oversample: usize,
    /// Score the generators' raw samples in every experiment but `refinement` (which has a row
    /// for each stage) instead of the grasps `gagrasp sample` returns (polished and ranked with
    /// `polish_steps` and `polish_oversample`).
    pub raw: bool,
    /// Never train: build the report from the score ledger and the models already trained.
    /// `data-efficiency` lists the models it lacks as pending; the other experiments stop with an
    /// error naming the first one.
    pub no_train: bool,
    /// Measure only this model for `params` (the child side of [`crate::Hooks::probe`]).
    pub probe: Option<String>,
    /// The physics engine every score is evaluated on.
    pub engine: sim::Engine,
}

impl ExperimentJob {
    /// `experiment` with the defaults: the synthesised dataset in `data/synth`, reports in
    /// `docs/results`, models in `runs/experiments`, the score ledger in `docs/results/scores`,
    /// GAGrasp, the matched SceneDiffuser-like model, FFHNet-like and the training-grasps control,
    /// small models trained for 300 updates, the default sampler ([`SamplerOptions::default`]),
    /// Rapier.
    pub fn new(experiment: Experiment) -> Self {
        ExperimentJob {
            experiment,
            data: "data/synth".into(),
            meshes: None,
            out: "docs/results".into(),
            runs: "runs/experiments".into(),
            scores: "docs/results/scores".into(),
            checkpoint: None,
            models: "gagrasp,scenediffuser-matched,ffhnet,training-grasps".into(),
            objects: None,
            split: "test".into(),
            sampling: SamplerOptions::default(),
            steps: 300,
            size: ModelSize::Small,
            fractions: "0.05,0.1,0.25,0.5,1".into(),
            scales: "1".into(),
            lambdas: "0,0.3,1,3,10".into(),
            lambda: 1.0,
            refine_iters: 100,
            polish_steps: synth::PolishConfig::default().steps,
            polish_oversample: synth::PolishConfig::default().oversample,
            raw: false,
            no_train: false,
            probe: None,
            engine: sim::Engine::Rapier,
        }
    }
}

/// What an experiment job produced.
#[derive(Clone, Debug, PartialEq)]
pub enum ExperimentOutcome {
    /// The report's path.
    Report(PathBuf),
    /// One model's cost figures (a probe run).
    Probe(Probe),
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

/// The sampling flags that reproduce `o`.
fn sampling_flags(o: &SamplerOptions) -> String {
    let mut s = format!(" --n {} --seed {}", o.n, o.seed);
    match o.method {
        SamplingMethod::Ancestral => s += " --ddim 0",
        SamplingMethod::Ddim { steps, eta } => s += &format!(" --ddim {steps} --eta {eta}"),
    }
    if o.guidance > 0.0 {
        s += &format!(" --guidance {}", o.guidance);
    }
    if let Some(k) = o.guidance_last {
        s += &format!(" --guidance-last {k}");
    }
    if let Some(c) = o.guidance_clip {
        s += &format!(" --guidance-clip {c}");
    }
    if o.guidance_penetration > 0.0 {
        s += &format!(" --guidance-penetration {}", o.guidance_penetration);
    }
    s += &format!(" --guide-at {} --batch {}", o.guide_at.name(), o.batch);
    s
}

/// The command line that reproduces `a`.
fn command_line(a: &ExperimentJob) -> String {
    format!(
        "gagrasp experiment {} --data {} --models {} --split {}{}{} --steps {} --size {} --fractions {} --lambdas {} --lambda {} --refine-iters {} --polish-steps {} --polish-oversample {}{}{}",
        a.experiment.name(),
        a.data.display(),
        a.models,
        a.split,
        a.objects.map_or(String::new(), |k| format!(" --objects {k}")),
        sampling_flags(&a.sampling),
        a.steps,
        a.size.name(),
        a.fractions,
        a.lambdas,
        a.lambda,
        a.refine_iters,
        a.polish_steps,
        a.polish_oversample,
        if a.raw { " --raw" } else { "" },
        if a.scales.trim() == "1" {
            String::new()
        } else {
            format!(" --scales {}", a.scales)
        },
    )
    .to_lowercase()
        + &a
            .checkpoint
            .as_ref()
            .map_or(String::new(), |c| format!(" --checkpoint {}", c.display()))
}

/// Runs `args`; `shipped` is the default GAGrasp checkpoint, `hooks` receive the progress.
pub fn run_experiment(
    args: &ExperimentJob,
    shipped: &Path,
    hooks: Hooks,
) -> Result<ExperimentOutcome> {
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
    if args.sampling.n == 0 || args.steps == 0 {
        return Err(ExperimentError::Input(
            "--n and --steps must be at least 1".into(),
        ));
    }
    model::pipeline::guidance_loss(args.sampling.guidance_penetration)?;
    model::SamplerSettings {
        polish_steps: args.polish_steps,
        polish_oversample: args.polish_oversample,
        ..model::SamplerSettings::default()
    }
    .polish()?;
    let hand = Arc::new(HandModel::shadowhand()?);
    let store = ModelStore {
        data: args.data.clone(),
        meshes: meshes.clone(),
        runs: args.runs.clone(),
        gagrasp_checkpoint: args
            .checkpoint
            .clone()
            .unwrap_or_else(|| shipped.to_path_buf()),
        seed: args.sampling.seed,
        steps: args.steps,
        gagrasp_size: args.size,
    };
    if let Some(name) = &args.probe {
        let probe = crate::probe::run_probe(ModelKind::parse(name)?, &store, &hand)?;
        return Ok(ExperimentOutcome::Probe(probe));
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
            engine: args.engine,
            polish_steps: if args.raw { 0 } else { args.polish_steps },
            polish_oversample: if args.raw { 1 } else { args.polish_oversample },
            ..Scoring::new(args.sampling)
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
        polish_steps: args.polish_steps,
        polish_oversample: args.polish_oversample,
        out: args.out.clone(),
        command: command_line(args),
        hand,
        hooks,
    };
    Ok(ExperimentOutcome::Report(run(args.experiment, &setup)?))
}
