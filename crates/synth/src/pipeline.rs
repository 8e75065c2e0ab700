//! A dataset synthesis run (`gagrasp synth`): read the split, build the tasks (sharded), run or
//! resume each object reporting to a [`Progress`], and write the dataset of everything on disk.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::dataset::{write_dataset, Manifest};
use crate::error::{Result, SynthError};
use crate::job::{JobConfig, ObjectProgress, ObjectTask, SynthJob};
use crate::neighbours::NeighbourSearch;
use crate::optim::Optimizer;
use crate::synth_hand::SynthHand;
use sim::job::multidex_mesh_path;
use sim::Progress;

/// A dataset synthesis run (`gagrasp synth`).
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetRun {
    /// Folder of MultiDex meshes (`DIR/<dataset>/<name>/<name>.stl`).
    pub objects: PathBuf,
    /// Split file: `{"train": [...], "validate" | "test": [...]}`.
    pub split: PathBuf,
    /// Accepted unique grasps per train object.
    pub per_object: usize,
    /// Accepted unique grasps per test object (default: `per_object`).
    pub per_test_object: Option<usize>,
    pub seed: u64,
    /// Output folder (chunks, shadowhand.pt, grasps.json, manifest.json).
    pub out: PathBuf,
    /// `i/n`: run only the objects at positions `i, i + n, …` of the split (train then test).
    pub shard: Option<String>,
    /// Continue from the chunks already under `out` (required when there are any).
    pub resume: bool,
    /// Only rebuild the dataset files from the chunks on disk (e.g. after copying shards together).
    pub merge_only: bool,
    /// `anneal` (DexGraspNet) or `adam` (with restarts).
    pub optimizer: String,
    /// Optimisation steps per attempt.
    pub steps: usize,
    /// Attempts per chunk file.
    pub chunk_size: usize,
    /// Worker threads (results do not depend on it).
    pub threads: usize,
    /// Only these objects (comma-separated `dataset+name`), for pilots.
    pub only: Vec<String>,
    /// Leave out split objects whose mesh is missing (recorded in the manifest) instead of failing.
    pub skip_missing: bool,
    /// Hand URDF (default: the built-in ShadowHand the evaluator uses).
    pub hand: Option<PathBuf>,
    /// SDF and decomposition cache (default: OUT/.cache, git-ignored).
    pub cache_dir: Option<PathBuf>,
    /// The engines every physics test of the acceptance runs on (a grasp must pass on each).
    pub engines: Vec<sim::Engine>,
    /// Share of the attempts that start from a grasp the object already kept, once it has one
    /// ([`crate::neighbours`]); 0 turns the search off (the configuration, and so the chunks, of
    /// a run made before it existed).
    pub neighbour_share: f64,
}

impl DatasetRun {
    /// A run of `per_object` grasps per object of `split` (meshes under `objects`) into `out`,
    /// with the defaults: seed 0, the annealing optimiser on 1,600 steps, 8 attempts per chunk, one
    /// thread, the built-in hand, every object, the acceptance on Rapier.
    pub fn new(
        objects: impl Into<PathBuf>,
        split: impl Into<PathBuf>,
        per_object: usize,
        out: impl Into<PathBuf>,
    ) -> Self {
        DatasetRun {
            objects: objects.into(),
            split: split.into(),
            per_object,
            per_test_object: None,
            seed: 0,
            out: out.into(),
            shard: None,
            resume: false,
            merge_only: false,
            optimizer: "anneal".into(),
            steps: 1600,
            chunk_size: 8,
            threads: 1,
            only: Vec::new(),
            skip_missing: false,
            hand: None,
            cache_dir: None,
            engines: crate::accept::AcceptanceConfig::default().engines,
            neighbour_share: NeighbourSearch::default().share,
        }
    }
}

/// The lock a synthesis run holds in its output directory (one writer per directory; shards write
/// into directories of their own and are merged afterwards).
pub const SYNTH_LOCK: &str = ".synth.lock";

/// What a run produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SynthSummary {
    pub manifest: PathBuf,
    pub files: Vec<PathBuf>,
    pub objects: usize,
    pub complete_objects: usize,
    pub grasps: usize,
    pub cpu_seconds: f64,
    pub accepted_per_cpu_hour: Option<f64>,
    pub cpu_seconds_per_grasp: Option<f64>,
    /// Share of attempts passing `strict`.
    pub strict_pass_rate: Option<f64>,
    /// Share of attempts accepted (clean `strict`, `isaac`, every perturbed run).
    pub acceptance_rate: Option<f64>,
    pub strict_success_rate: Option<f64>,
    pub diversity_rad: Option<f64>,
    /// Objects listed as not holdable under `strict` with margin.
    pub not_holdable: Vec<String>,
}

/// A parsed split: `(name, "train" | "test")` in file order, train first.
pub fn read_split(path: &Path) -> Result<Vec<(String, String)>> {
    let fault = |message: String| SynthError::Split {
        path: path.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| fault(format!("cannot read: {e}")))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| fault(format!("not JSON: {e}")))?;
    let obj = value
        .as_object()
        .ok_or_else(|| fault("not a JSON object".into()))?;
    let list = |key: &str| -> Result<Option<Vec<String>>> {
        match obj.get(key) {
            None => Ok(None),
            Some(v) => {
                let arr = v
                    .as_array()
                    .ok_or_else(|| fault(format!("`{key}` is not a list")))?;
                arr.iter()
                    .enumerate()
                    .map(|(i, s)| {
                        s.as_str()
                            .map(str::to_string)
                            .ok_or_else(|| fault(format!("`{key}`[{i}] is not a string")))
                    })
                    .collect::<Result<Vec<_>>>()
                    .map(Some)
            }
        }
    };
    let train = list("train")?.ok_or_else(|| fault("no `train` list".into()))?;
    let test = match list("test")? {
        Some(t) => t,
        None => list("validate")?.ok_or_else(|| fault("no `test` or `validate` list".into()))?,
    };
    let mut out: Vec<(String, String)> = Vec::new();
    for (name, split) in train
        .into_iter()
        .map(|n| (n, "train"))
        .chain(test.into_iter().map(|n| (n, "test")))
    {
        if out.iter().any(|(n, _)| *n == name) {
            return Err(fault(format!("object {name} is listed twice")));
        }
        if name.is_empty() || name.contains('/') || name.contains("..") {
            return Err(fault(format!("object name {name:?} is not a plain name")));
        }
        out.push((name, split.into()));
    }
    Ok(out)
}

/// Parses `i/n` with `i < n`.
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad =
        || SynthError::InvalidArgument(format!("--shard {s:?}: expected i/n with 0 <= i < n"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// Loads the hand for synthesis: a URDF `path`, or the built-in ShadowHand, whose collision
/// primitives are the ones the evaluator (`gagrasp eval`'s default hand) simulates. The shared
/// sr_grasp_description URDF carries only millimetre-sized finger collision boxes, so under it the
/// simulated object falls through the fingers.
pub fn load_synth_hand(path: Option<&Path>) -> Result<SynthHand> {
    SynthHand::new(sim::job::load_hand(path)?)
}

/// Runs `args`, reporting grasps accepted to `progress`.
pub fn run_synth(args: &DatasetRun, progress: &dyn Progress) -> Result<SynthSummary> {
    if args.threads == 0 {
        return Err(SynthError::InvalidArgument(
            "--threads must be at least 1".into(),
        ));
    }
    let optimizer = Optimizer::parse(&args.optimizer, args.steps).ok_or_else(|| {
        SynthError::InvalidArgument(format!(
            "--optimizer {:?}: expected anneal or adam",
            args.optimizer
        ))
    })?;
    if !(0.0..=1.0).contains(&args.neighbour_share) {
        return Err(SynthError::InvalidArgument(format!(
            "--neighbour-share {}: expected a share in [0, 1]",
            args.neighbour_share
        )));
    }
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let split = read_split(&args.split)?;
    for o in &args.only {
        if !split.iter().any(|(n, _)| n == o) {
            return Err(SynthError::InvalidArgument(format!(
                "--only {o}: not in the split"
            )));
        }
    }
    let mut tasks = Vec::new();
    let mut skipped = Vec::new();
    for (name, part) in split {
        if !args.only.is_empty() && !args.only.contains(&name) {
            continue;
        }
        let mesh = multidex_mesh_path(&args.objects, &name);
        if !mesh.is_file() {
            if args.skip_missing {
                skipped.push((name, format!("mesh {} does not exist", mesh.display())));
                continue;
            }
            return Err(SynthError::Object {
                object: name,
                path: mesh,
                message: "mesh file does not exist (pass --skip-missing to leave it out)".into(),
            });
        }
        let target = if part == "train" {
            args.per_object
        } else {
            args.per_test_object.unwrap_or(args.per_object)
        };
        tasks.push(ObjectTask {
            name,
            split: part,
            mesh,
            target,
        });
    }
    let chunks_dir = args.out.join("chunks");
    let has_chunks = std::fs::read_dir(&chunks_dir).is_ok_and(|mut d| d.next().is_some());
    if has_chunks && !args.resume && !args.merge_only {
        return Err(SynthError::InvalidArgument(format!(
            "{} already holds chunks: pass --resume to continue that run",
            chunks_dir.display()
        )));
    }
    let _lock = geom::OutputLock::acquire(&args.out, SYNTH_LOCK, "synthesis run")?;
    let ignore = args.out.join(".gitignore");
    if !ignore.exists() {
        geom::write_atomic(&ignore, format!(".cache/\n{SYNTH_LOCK}\n").as_bytes())?;
    }
    let cache = args
        .cache_dir
        .clone()
        .unwrap_or_else(|| args.out.join(".cache"));
    let mut config = JobConfig {
        chunk_size: args.chunk_size,
        ..JobConfig::new(args.seed, optimizer)
    };
    config.acceptance.engines = args.engines.clone();
    config.neighbours = (args.neighbour_share > 0.0).then(|| NeighbourSearch {
        share: args.neighbour_share,
        ..NeighbourSearch::default()
    });
    let hand = load_synth_hand(args.hand.as_deref())?;
    let job = SynthJob::new(config, hand, &args.out, &cache)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()
        .map_err(|e| SynthError::InvalidArgument(format!("thread pool: {e}")))?;
    let mine = |k: usize| shard.is_none_or(|(i, n)| k % n == i);
    let total: usize = tasks
        .iter()
        .enumerate()
        .filter(|(k, _)| mine(*k))
        .map(|(_, t)| t.target)
        .sum();
    if !args.merge_only {
        progress.start(total, 0);
    }
    let mut done_before = 0usize;
    let mut done: Vec<ObjectProgress> = Vec::new();
    pool.install(|| -> Result<()> {
        for (k, task) in tasks.iter().enumerate() {
            let compute = mine(k) && !args.merge_only;
            let outcome = job.run_object(task, compute, |p| {
                if compute {
                    progress.update(
                        done_before + p.kept.len(),
                        &format!("{} {}/{}", p.task.name, p.kept.len(), p.task.target),
                    );
                    progress.log(&format!(
                        "{} chunk {}: {} attempts, {} pass strict, {} clean, {} isaac, {} hold with margin, {}/{} kept, {:.0} cpu-s",
                        p.task.name,
                        p.chunks - 1,
                        p.attempts,
                        p.strict_passed,
                        p.strict_clean,
                        p.isaac_passed,
                        p.accepted,
                        p.kept.len(),
                        p.task.target,
                        p.cpu_seconds
                    ));
                }
            });
            let p = match outcome {
                Ok(p) => p,
                Err(SynthError::Object {
                    object, message, ..
                }) => {
                    progress.note(&format!("skipping {object}: {message}"));
                    skipped.push((object, message));
                    continue;
                }
                Err(e) => return Err(e),
            };
            if compute {
                done_before += p.kept.len();
                done.push(p);
                write_all(&job, &tasks, &done, &skipped, args)?;
            } else {
                done.push(p);
            }
        }
        Ok(())
    })?;
    progress.finish();
    let (manifest, files) = write_all(&job, &tasks, &done, &skipped, args)?;
    Ok(summary(&manifest, files))
}

/// Writes the dataset of everything on disk: the objects done so far in this run plus whatever
/// chunks exist for the others.
fn write_all(
    job: &SynthJob,
    tasks: &[ObjectTask],
    progress: &[ObjectProgress],
    skipped: &[(String, String)],
    args: &DatasetRun,
) -> Result<(Manifest, Vec<PathBuf>)> {
    let mut all = Vec::with_capacity(tasks.len());
    for t in tasks {
        if skipped.iter().any(|(name, _)| *name == t.name) {
            continue;
        }
        match progress.iter().find(|p| p.task.name == t.name) {
            Some(p) => all.push(p.clone()),
            None => all.push(job.run_object(t, false, |_| {})?),
        }
    }
    write_dataset(
        job.hand_model(),
        &job.config,
        &all,
        skipped.to_vec(),
        &command_line(args),
        &args.out,
    )
}

/// The command that reproduces `args` (`gagrasp synth …`).
pub fn command_line(a: &DatasetRun) -> String {
    let mut s = format!(
        "gagrasp synth --objects {} --split {} --per-object {} --seed {} --out {} --optimizer {} --steps {} --chunk-size {}",
        a.objects.display(),
        a.split.display(),
        a.per_object,
        a.seed,
        a.out.display(),
        a.optimizer,
        a.steps,
        a.chunk_size
    );
    if let Some(t) = a.per_test_object {
        s += &format!(" --per-test-object {t}");
    }
    if !a.only.is_empty() {
        s += &format!(" --only {}", a.only.join(","));
    }
    if a.skip_missing {
        s += " --skip-missing";
    }
    if let Some(h) = &a.hand {
        s += &format!(" --hand {}", h.display());
    }
    if a.engines != crate::accept::AcceptanceConfig::default().engines {
        let names: Vec<&str> = a.engines.iter().map(|e| e.name()).collect();
        s += &format!(" --engine {}", names.join(","));
    }
    s
}

fn summary(m: &Manifest, files: Vec<PathBuf>) -> SynthSummary {
    SynthSummary {
        manifest: files[2].clone(),
        files,
        objects: m.totals.objects,
        complete_objects: m.totals.complete_objects,
        grasps: m.totals.grasps,
        cpu_seconds: m.totals.cpu_seconds,
        accepted_per_cpu_hour: m.totals.accepted_per_cpu_hour,
        cpu_seconds_per_grasp: m.totals.cpu_seconds_per_grasp,
        strict_pass_rate: m.totals.strict_pass_rate,
        acceptance_rate: m.totals.acceptance_rate,
        strict_success_rate: m.totals.strict_success_rate,
        diversity_rad: m.totals.diversity_rad,
        not_holdable: m.not_holdable.iter().map(|o| o.name.clone()).collect(),
    }
}
