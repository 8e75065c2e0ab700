//! `gagrasp experiment`: run one of the paper's experiments and name its report.

use crate::choice;
use crate::progress::{CountBar, TrainBar};
use crate::sampling::SamplingFlags;
use experiments::models::{ModelKind, ModelStore};
use experiments::probe::Probe;
use experiments::{
    run_experiment, Experiment, ExperimentError, ExperimentJob, ExperimentOutcome, Hooks,
};
use model::ModelSize;
use std::path::PathBuf;
use std::process::ExitCode;

/// The defaults of `gagrasp experiment`, owned by [`ExperimentJob::new`].
fn defaults() -> ExperimentJob {
    ExperimentJob::new(Experiment::Params)
}

/// Arguments of `gagrasp experiment`.
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// The experiment.
    #[arg(value_parser = choice::parser::<Experiment>())]
    experiment: Experiment,
    /// The synthesised dataset (its manifest gives the train/test split).
    #[arg(long, default_value_os_t = defaults().data)]
    data: PathBuf,
    /// Object meshes (MultiDex layout); default: the shared MultiDex objects.
    #[arg(long)]
    meshes: Option<PathBuf>,
    /// Where reports and plots go.
    #[arg(long, default_value_os_t = defaults().out)]
    out: PathBuf,
    /// Where models trained by experiments are kept (re-used by later runs).
    #[arg(long, default_value_os_t = defaults().runs)]
    runs: PathBuf,
    /// The score ledger: every score computed, kept for later runs (committed with the reports,
    /// so a fresh clone rebuilds them without training again).
    #[arg(long, default_value_os_t = defaults().scores)]
    scores: PathBuf,
    /// The GAGrasp checkpoint trained on all the data (default: the shipped one).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Models, comma-separated: gagrasp, scenediffuser, scenediffuser-matched, ffhnet,
    /// ffhnet-canonical, and the object-agnostic control training-grasps (grasps of random
    /// training objects, placed at the object's centroid).
    #[arg(long, default_value_t = defaults().models)]
    models: String,
    /// Score on at most this many objects of the split (evenly spaced by name).
    #[arg(long)]
    objects: Option<usize>,
    #[command(flatten)]
    sampling: SamplingFlags,
    /// The split scored on.
    #[arg(long, default_value_t = defaults().split)]
    split: String,
    /// Updates for every model an experiment trains.
    #[arg(long, default_value_t = defaults().steps)]
    steps: usize,
    /// Size of the GAGrasp models an experiment trains.
    #[arg(long, value_parser = choice::parser::<ModelSize>(), default_value = defaults().size.name())]
    size: ModelSize,
    /// Training-set fractions of `data-efficiency`, comma-separated.
    #[arg(long, default_value_t = defaults().fractions)]
    fractions: String,
    /// Object scale factors of `object-size`, comma-separated (1: as they are).
    #[arg(long, default_value_t = defaults().scales)]
    scales: String,
    /// Guidance weights of `lambda-sweep`, comma-separated.
    #[arg(long, default_value_t = defaults().lambdas)]
    lambdas: String,
    /// Guidance weight of `refinement`.
    #[arg(long, default_value_t = defaults().lambda)]
    lambda: f64,
    /// Steps of standalone `refine` after sampling, in `refinement`.
    #[arg(long, default_value_t = defaults().refine_iters)]
    refine_iters: usize,
    /// Steps of the post-sampling polish (`sample --polish-steps`) in `refinement`'s polish row
    /// (0: no such row).
    #[arg(long, default_value_t = defaults().polish_steps)]
    polish_steps: usize,
    /// Grasps drawn and polished per grasp scored in the polish row, the lowest-energy ones
    /// scored (`sample --polish-oversample`).
    #[arg(long, default_value_t = defaults().polish_oversample)]
    polish_oversample: usize,
    /// Score the generators' raw samples instead of polished and ranked ones (`sample
    /// --polish-steps 0`) in every experiment but `refinement`, which scores each stage.
    #[arg(long)]
    raw: bool,
    /// Never train: build the report from the score ledger and the models already trained.
    /// `data-efficiency` lists the models it lacks as pending; the other experiments stop with an
    /// error naming the first one.
    #[arg(long)]
    no_train: bool,
    /// Internal: measure one model for `params` and print JSON.
    #[arg(long, hide = true)]
    probe: Option<String>,
    /// The physics engine every score is evaluated on (its scores are kept apart in the ledger).
    #[arg(long, default_value = defaults().engine.name(), value_parser = choice::parser::<sim::Engine>())]
    engine: sim::Engine,
}

impl Args {
    fn job(&self) -> anyhow::Result<ExperimentJob> {
        Ok(ExperimentJob {
            experiment: self.experiment,
            data: self.data.clone(),
            meshes: self.meshes.clone(),
            out: self.out.clone(),
            runs: self.runs.clone(),
            scores: self.scores.clone(),
            checkpoint: self.checkpoint.clone(),
            models: self.models.clone(),
            objects: self.objects,
            split: self.split.clone(),
            steps: self.steps,
            size: self.size,
            fractions: self.fractions.clone(),
            scales: self.scales.clone(),
            lambdas: self.lambdas.clone(),
            lambda: self.lambda,
            refine_iters: self.refine_iters,
            polish_steps: self.polish_steps,
            polish_oversample: self.polish_oversample,
            raw: self.raw,
            no_train: self.no_train,
            probe: self.probe.clone(),
            sampling: self.sampling.options()?,
            engine: self.engine,
        })
    }
}

/// Runs the experiment and names its report (a probe prints its measurement as one JSON line).
pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    args.engine.check_available()?;
    let shipped = match &args.checkpoint {
        Some(c) => c.clone(),
        None => crate::shipped::checkpoint()?,
    };
    let hooks = Hooks {
        scoring: Box::new(CountBar::transient("objects")),
        training: TrainBar::boxed,
        probe: probe_in_child,
    };
    match run_experiment(&args.job()?, &shipped, hooks)? {
        ExperimentOutcome::Report(report) => println!("report written to {}", report.display()),
        ExperimentOutcome::Probe(probe) => println!("{}", serde_json::to_string(&probe)?),
    }
    Ok(ExitCode::SUCCESS)
}

/// Measures `kind` in a child process of this executable (`experiment params --probe MODEL`), so
/// that its peak memory is its own, and reads the child's one JSON line.
fn probe_in_child(kind: ModelKind, store: &ModelStore) -> experiments::Result<Probe> {
    let fail = |message: String| ExperimentError::Input(message);
    let exe =
        std::env::current_exe().map_err(|e| fail(format!("cannot find this executable: {e}")))?;
    let output = std::process::Command::new(exe)
        .args(["experiment", "params", "--probe", kind.name()])
        .args(["--size", store.gagrasp_size.name()])
        .arg("--data")
        .arg(&store.data)
        .arg("--meshes")
        .arg(&store.meshes)
        .arg("--checkpoint")
        .arg(&store.gagrasp_checkpoint)
        .args(["--seed", &store.seed.to_string()])
        .output()
        .map_err(|e| fail(format!("cannot run the probe of {}: {e}", kind.name())))?;
    if !output.status.success() {
        return Err(fail(format!(
            "the probe of {} failed: {}",
            kind.name(),
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&output.stdout);
    let line = text
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .unwrap_or("");
    serde_json::from_str(line).map_err(|e| {
        fail(format!(
            "the probe of {} printed no result ({e}): {text}",
            kind.name()
        ))
    })
}
