//! The experiments of the paper's Figure 3 and Table I, each writing `OUT/<name>.md` (tables) with
//! PNG plots beside it and the raw scores as `OUT/<name>.json`.
//!
//! * `data-efficiency`: success and diversity against the share of training grasps kept;
//! * `ood-poses`: canonical poses against uniformly random SO(3) rotations plus translations;
//! * `refinement`: lambda = 0 against lambda > 0 for the iterative generators;
//! * `lambda-sweep`: success, contact count and fingertip-only share against lambda (GAGrasp);
//! * `params`: parameter count, time per training update and peak memory of every model;
//! * `object-size`: per-object success against the bounding-box diagonal, every model.

use crate::bars::{BarChart, Measure};
use crate::error::{ExperimentError, Result};
use crate::ledger::{score_key, Ledger};
use crate::models::{ModelKind, ModelStore};
use crate::objects::{split_diagonal_range, split_objects, TestObject};
use crate::plot::{Chart, Series};
use crate::probe::Probe;
use crate::report::Report;
use crate::score::{score, Score, Scoring};
use hand::HandModel;
use model::progress::{Silent, TrainObserver};
use sim::{Progress, Quiet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Which experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Experiment {
    DataEfficiency,
    OodPoses,
    Refinement,
    LambdaSweep,
    Params,
    ObjectSize,
}

impl Experiment {
    /// Every experiment, in the order the command line lists them.
    pub const ALL: [Experiment; 6] = [
        Experiment::DataEfficiency,
        Experiment::OodPoses,
        Experiment::Refinement,
        Experiment::LambdaSweep,
        Experiment::Params,
        Experiment::ObjectSize,
    ];

    /// One line on the experiment.
    pub fn help(self) -> &'static str {
        match self {
            Experiment::DataEfficiency => {
                "Success against the share of training data (paper fig. 3)"
            }
            Experiment::OodPoses => "Canonical against random object poses (paper table 1)",
            Experiment::Refinement => {
                "Guidance and standalone refinement against none (paper table 2)"
            }
            Experiment::LambdaSweep => "Success and grasp type against the guidance weight",
            Experiment::Params => "Parameter counts, training and sampling speed of every model",
            Experiment::ObjectSize => "Success against object size",
        }
    }

    /// The report's file stem.
    pub fn name(self) -> &'static str {
        match self {
            Experiment::DataEfficiency => "data-efficiency",
            Experiment::OodPoses => "ood-poses",
            Experiment::Refinement => "refinement",
            Experiment::LambdaSweep => "lambda-sweep",
            Experiment::Params => "params",
            Experiment::ObjectSize => "object-size",
        }
    }
}

/// What the caller lends an experiment: the progress displays (the binary's bars, or none) and the
/// way to measure a model's cost in a fresh process (the binary re-runs itself; see
/// [`crate::probe`]).
pub struct Hooks {
    /// Scoring, object by object.
    pub scoring: Box<dyn Progress + Send>,
    /// A fresh observer for each model the experiment trains.
    pub training: fn() -> Box<dyn TrainObserver>,
    /// Measures one model for `params`.
    pub probe: fn(ModelKind, &ModelStore) -> Result<Probe>,
}

impl Hooks {
    /// Hooks that report nothing and measure in this process.
    pub fn quiet() -> Self {
        fn silent() -> Box<dyn TrainObserver> {
            Box::new(Silent)
        }
        Hooks {
            scoring: Box::new(Quiet),
            training: silent,
            probe: crate::probe::in_process,
        }
    }
}

/// Everything an experiment needs.
pub struct Setup {
    pub store: ModelStore,
    pub models: Vec<ModelKind>,
    pub objects: Vec<TestObject>,
    pub scoring: Scoring,
    pub fractions: Vec<f64>,
    pub lambdas: Vec<f64>,
    /// Object scale factors of `object-size` (1: the objects as they are).
    pub scales: Vec<f64>,
    /// Where scores are kept across runs.
    pub ledger: Ledger,
    /// Never train: a score that needs a model trained fails with
    /// [`ExperimentError::Untrained`] (`data-efficiency` lists it as pending instead).
    pub no_train: bool,
    /// Lambda of the refinement experiment.
    pub lambda: f64,
    /// Standalone refinement steps of the refinement experiment.
    pub refine_iters: usize,
    /// Polish steps of the refinement experiment's polish row (0: none).
    pub polish_steps: usize,
    /// Grasps drawn and polished per grasp scored in the polish row.
    pub polish_oversample: usize,
    pub out: PathBuf,
    pub command: String,
    pub hand: Arc<HandModel>,
    pub hooks: Hooks,
}

/// Loads the objects of `part` for `setup`-style runs.
pub fn load_objects(
    data: &Path,
    meshes: &Path,
    part: &str,
    limit: Option<usize>,
    runs: &Path,
) -> Result<Vec<TestObject>> {
    split_objects(data, meshes, part, limit, &runs.join("decomposition"))
}

fn pct(x: f64) -> String {
    format!("{:.1}", 100.0 * x)
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".into(), |v| format!("{v:.digits$}"))
}

/// A rate in percent with one decimal, `-` when absent.
fn opt_pct(x: Option<f64>) -> String {
    opt(x.map(|v| 100.0 * v), 1)
}

fn score_row(label: &str, s: &Score) -> Vec<String> {
    vec![
        label.to_string(),
        pct(s.strict_clean()),
        pct(s.isaac_clean()),
        pct(s.strict()),
        pct(s.isaac()),
        opt(s.diversity(), 3),
        opt(s.penetration(), 2),
        opt(s.contacts(), 2),
        opt_pct(s.fingertip_share()),
    ]
}

/// Writes `OUT/<file>` (and links it from `report`): a bar per row of `scores` for clean `strict`,
/// clean `isaac` and `strict` success at any depth, so the wedged grasps that only the last counts
/// stand out.
fn success_bars(
    setup: &Setup,
    report: &mut Report,
    file: &str,
    title: &str,
    scores: &[(String, Score)],
) -> Result<()> {
    let measure = |name: &str, rate: fn(&Score) -> f64| Measure {
        name: name.into(),
        values: scores.iter().map(|(_, s)| 100.0 * rate(s)).collect(),
    };
    BarChart {
        title: title.into(),
        value_label: "success (%)".into(),
        rows: scores.iter().map(|(label, _)| label.clone()).collect(),
        measures: vec![
            measure("strict clean", Score::strict_clean),
            measure("isaac clean", Score::isaac_clean),
            measure("strict, any depth", Score::strict),
        ],
        range: (0.0, 100.0),
    }
    .write_png(&setup.out.join(file))?;
    report.image(file, &format!("{title}: success per row"));
    Ok(())
}

/// The score table's columns: clean `strict` success first, the headline (EVAL_PROTOCOL.md).
const SCORE_HEADER: [&str; 9] = [
    "",
    "strict clean %",
    "isaac clean %",
    "strict success %",
    "isaac success %",
    "diversity (rad)",
    "penetration (mm)",
    "contacts",
    "fingertip-only %",
];

/// Scores `kind` (trained on `fraction`; trained first if it is not yet) with `scoring`, re-using
/// the score the ledger keeps for the same model, objects and scoring, so experiments that share a
/// configuration (the canonical scores of `ood-poses`, `refinement`, `object-size`, the sweep's
/// lambda = 0) pay for it once, in this run or any earlier one.
fn cached_score(setup: &Setup, kind: ModelKind, fraction: f64, scoring: &Scoring) -> Result<Score> {
    cached_score_on(setup, &setup.objects, kind, fraction, scoring)
}

/// [`cached_score`] on `objects` instead of the setup's.
fn cached_score_on(
    setup: &Setup,
    objects: &[TestObject],
    kind: ModelKind,
    fraction: f64,
    scoring: &Scoring,
) -> Result<Score> {
    let names: Vec<&str> = objects.iter().map(|o| o.name.as_str()).collect();
    let identity = setup.store.identity(kind, fraction)?;
    let key = score_key(kind.name(), &identity, &names, &scoring.key());
    let present = setup.store.weights_fingerprint(kind, fraction);
    if let Some(s) = setup.ledger.get(&key, present.as_deref()) {
        return Ok(s);
    }
    if setup.no_train && setup.store.needs_training(kind, fraction) {
        return Err(ExperimentError::Untrained(format!(
            "{} at fraction {fraction} ({})",
            kind.name(),
            crate::models::describe(&setup.store.location(kind, fraction))
        )));
    }
    let generator = setup.store.generator(
        kind,
        fraction,
        &setup.hand,
        (setup.hooks.training)().as_mut(),
    )?;
    let s = score(
        generator.as_ref(),
        &setup.hand,
        objects,
        scoring,
        setup.hooks.scoring.as_ref(),
    )?;
    setup
        .ledger
        .put(&key, setup.store.weights_fingerprint(kind, fraction), &s)?;
    Ok(s)
}

/// Runs `experiment` and returns the report's path.
pub fn run(experiment: Experiment, setup: &Setup) -> Result<PathBuf> {
    std::fs::create_dir_all(&setup.out).map_err(|e| {
        ExperimentError::Input(format!("cannot create {}: {e}", setup.out.display()))
    })?;
    let mut report = Report::new(experiment.name(), &setup.command);
    if experiment != Experiment::Params {
        let guides = matches!(experiment, Experiment::Refinement | Experiment::LambdaSweep);
        report.line(&format!(
            "Objects: {} ({}); {} grasps per object; seed {}; {}{}.",
            setup.objects.len(),
            setup
                .objects
                .iter()
                .map(|o| o.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            setup.scoring.sampling.n,
            setup.scoring.sampling.seed,
            match setup.scoring.sampling.method {
                model::SamplingMethod::Ancestral => "ancestral sampling (100 steps)".to_string(),
                model::SamplingMethod::Ddim { steps, eta } => {
                    format!("DDIM sampling on {steps} steps, eta {eta}")
                }
            },
            if guides {
                let s = &setup.scoring.sampling;
                format!(
                    "; guidance on the steps t < {}, clip {} ({}){}",
                    s.guidance_last.map_or("T".to_string(), |k| k.to_string()),
                    s.guidance_clip
                        .map_or("none".to_string(), |c| c.to_string()),
                    s.guide_at.name(),
                    if s.guidance_penetration > 0.0 {
                        format!(", penetration term weight {}", s.guidance_penetration)
                    } else {
                        String::new()
                    }
                )
            } else {
                String::new()
            }
        ));
        report.line(&format!(
            "A hand sunk deep into an object can hold it wedged, so the `clean` columns count only the grasps that pass with the hand at most {} mm inside the object (the headline is `strict clean`).",
            sim::protocol::MAX_PENETRATION_MM
        ));
    }
    if !matches!(experiment, Experiment::Params | Experiment::Refinement) {
        let s = &setup.scoring;
        report.line(&if s.polish_steps > 0 {
            format!(
                "Every generator's samples are scored as `gagrasp sample` returns them: drawn {} per grasp scored, polished for {} steps on the synthesis energy (on the whole mesh, also in the single-view rows), the lowest-energy ones kept.",
                s.polish_oversample, s.polish_steps
            )
        } else {
            "Every generator's raw samples are scored, unpolished.".to_string()
        });
    }
    let mut scores: Vec<(String, Score)> = Vec::new();
    match experiment {
        Experiment::DataEfficiency => data_efficiency(setup, &mut report, &mut scores)?,
        Experiment::OodPoses => ood_poses(setup, &mut report, &mut scores)?,
        Experiment::Refinement => refinement(setup, &mut report, &mut scores)?,
        Experiment::LambdaSweep => lambda_sweep(setup, &mut report, &mut scores)?,
        Experiment::Params => params(setup, &mut report)?,
        Experiment::ObjectSize => object_size(setup, &mut report, &mut scores)?,
    }
    let json = serde_json::to_string_pretty(
        &scores
            .iter()
            .map(|(k, s)| serde_json::json!({"run": k, "score": s}))
            .collect::<Vec<_>>(),
    )
    .map_err(|e| ExperimentError::Input(e.to_string()))?;
    geom::write_atomic(
        &setup.out.join(format!("{}.json", experiment.name())),
        json.as_bytes(),
    )?;
    report.write(&setup.out.join(format!("{}.md", experiment.name())))
}

/// Where each model of the report is; one not on this machine was scored from the ledger.
fn models_trained_note(setup: &Setup, report: &mut Report, fraction: f64) {
    for &m in &setup.models {
        report.line(&format!(
            "- `{}`: {}",
            m.name(),
            crate::models::describe(&setup.store.location(m, fraction))
        ));
    }
}

fn data_efficiency(
    setup: &Setup,
    report: &mut Report,
    scores: &mut Vec<(String, Score)>,
) -> Result<()> {
    report.line(&format!(
        "Every model trained for {} updates (seed {}) on the first fraction of each training object's grasps; GAGrasp at fraction 1 is the main checkpoint.",
        setup.store.steps, setup.store.seed
    ));
    let mut rows = Vec::new();
    let mut pending = Vec::new();
    let mut clean: Vec<Series> = Vec::new();
    let mut isaac: Vec<Series> = Vec::new();
    let mut strict: Vec<Series> = Vec::new();
    let mut diversity: Vec<Series> = Vec::new();
    for &m in &setup.models {
        let series = || Series {
            name: m.name().into(),
            points: Vec::new(),
        };
        let (mut sc, mut si, mut ss, mut sd) = (series(), series(), series(), series());
        for &f in &setup.fractions {
            let label = format!("{} @ {}%", m.name(), 100.0 * f);
            let s = match cached_score(setup, m, f, &setup.scoring) {
                Err(ExperimentError::Untrained(_)) => {
                    pending.push(label);
                    continue;
                }
                s => s?,
            };
            rows.push(score_row(&label, &s));
            sc.points.push((100.0 * f, 100.0 * s.strict_clean()));
            si.points.push((100.0 * f, 100.0 * s.isaac()));
            ss.points.push((100.0 * f, 100.0 * s.strict()));
            if let Some(d) = s.diversity() {
                sd.points.push((100.0 * f, d));
            }
            scores.push((label, s));
        }
        clean.push(sc);
        isaac.push(si);
        strict.push(ss);
        diversity.push(sd);
    }
    report.table(&SCORE_HEADER, &rows);
    if !pending.is_empty() {
        report.line(&format!(
            "Pending (built with `--no-train`; these models are not trained yet): {}.",
            pending.join(", ")
        ));
    }
    let charts = [
        (
            "clean",
            "clean strict success",
            "success (%)",
            clean,
            Some((0.0, 100.0)),
        ),
        (
            "success",
            "isaac success",
            "success (%)",
            isaac,
            Some((0.0, 100.0)),
        ),
        (
            "strict",
            "strict success",
            "success (%)",
            strict,
            Some((0.0, 100.0)),
        ),
        ("diversity", "diversity", "diversity (rad)", diversity, None),
    ];
    for (file, title, y_label, series, y_range) in charts {
        let name = format!("data-efficiency-{file}.png");
        Chart {
            title: format!("Data efficiency: {title}"),
            x_label: "training grasps kept (%, log scale)".into(),
            y_label: y_label.into(),
            series,
            lines: true,
            y_range,
            log_x: true,
        }
        .write_png(&setup.out.join(&name))?;
        report.image(&name, &format!("{title} against training-set size"));
    }
    Ok(())
}

fn ood_poses(setup: &Setup, report: &mut Report, scores: &mut Vec<(String, Score)>) -> Result<()> {
    report.line(&format!(
        "Each test object is shown in one uniformly random rotation (SO(3)) plus a translation uniform in +-{} m per axis (seeded by the object's name); the sampled grasps are mapped back by the inverse transform and evaluated on the canonical mesh. Models trained on canonical poses only (FFHNet-like: with its random-pose augmentation). The single-view rows show each model, in the canonical pose, only the points a depth camera sees from one direction (seeded per object; 2 mm pixels), resampled to its point count: the model is not told the cloud is partial.",
        setup.scoring.reach
    ));
    models_trained_note(setup, report, 1.0);
    let mut rows = Vec::new();
    for &m in &setup.models {
        let canonical = cached_score(setup, m, 1.0, &setup.scoring)?;
        let posed_scoring = Scoring {
            random_pose: Some(setup.scoring.sampling.seed ^ 0x000d_05e5),
            ..setup.scoring
        };
        let posed = cached_score(setup, m, 1.0, &posed_scoring)?;
        let partial_scoring = Scoring {
            partial_view: true,
            ..setup.scoring
        };
        let partial = cached_score(setup, m, 1.0, &partial_scoring)?;
        rows.push(score_row(&format!("{} canonical", m.name()), &canonical));
        rows.push(score_row(&format!("{} random pose", m.name()), &posed));
        rows.push(score_row(
            &format!("{} single view (canonical pose)", m.name()),
            &partial,
        ));
        scores.push((format!("{} canonical", m.name()), canonical));
        scores.push((format!("{} random pose", m.name()), posed));
        scores.push((format!("{} single view", m.name()), partial));
    }
    report.table(&SCORE_HEADER, &rows);
    success_bars(setup, report, "ood-poses.png", "Object poses", scores)
}

fn refinement(setup: &Setup, report: &mut Report, scores: &mut Vec<(String, Score)>) -> Result<()> {
    report.line(&format!(
        "Three ways to refine the samples, against none: guidance mu_hat = mu - lambda grad L_phys with lambda = {} on the denoising steps t < {} (iterative generators only; the paper's L_phys), standalone `refine` of the unguided samples for {} steps (any generator; L_phys + 0.1 L_pen, the settings of `gagrasp refine`), and the polish `gagrasp sample` applies by default, {} annealing steps on the synthesis energy (contact distance, penetration, self-penetration, joint limits, force closure on thumb and finger pads) from each unguided sample{}.",
        setup.lambda,
        setup
            .scoring
            .sampling
            .guidance_last
            .map_or("T".to_string(), |k| k.to_string()),
        setup.refine_iters,
        setup.polish_steps,
        if setup.polish_oversample > 1 {
            format!(
                ", drawing {} times the grasps scored and keeping those of lowest final energy",
                setup.polish_oversample
            )
        } else {
            String::new()
        }
    ));
    models_trained_note(setup, report, 1.0);
    let mut rows = Vec::new();
    for &m in &setup.models {
        let generator =
            setup
                .store
                .generator(m, 1.0, &setup.hand, (setup.hooks.training)().as_mut())?;
        let raw = setup.scoring.raw();
        let mut runs = vec![(format!("{} lambda=0", m.name()), raw)];
        if generator.iterative().is_some() {
            runs.push((
                format!("{} lambda={}", m.name(), setup.lambda),
                raw.guided(setup.lambda),
            ));
        } else {
            report.line(&format!(
                "- `{}` samples in one shot: no guidance possible, refine only.",
                m.name()
            ));
        }
        let after = [
            (
                "refine",
                setup.refine_iters,
                Scoring {
                    refine_iters: setup.refine_iters,
                    ..raw
                },
            ),
            (
                "polish",
                setup.polish_steps,
                Scoring {
                    polish_steps: setup.polish_steps,
                    polish_oversample: setup.polish_oversample,
                    ..raw
                },
            ),
        ];
        for (stage, steps, scoring) in after.into_iter().filter(|(_, steps, _)| *steps > 0) {
            let kept = match scoring.polish_oversample {
                k if k > 1 && stage == "polish" => format!(", best 1 of {k}"),
                _ => String::new(),
            };
            runs.push((
                format!("{} lambda=0 + {stage} {steps}{kept}", m.name()),
                scoring,
            ));
        }
        for (label, scoring) in runs {
            let s = cached_score(setup, m, 1.0, &scoring)?;
            rows.push(score_row(&label, &s));
            scores.push((label, s));
        }
    }
    report.table(&SCORE_HEADER, &rows);
    success_bars(setup, report, "refinement.png", "Refinement", scores)
}

fn lambda_sweep(
    setup: &Setup,
    report: &mut Report,
    scores: &mut Vec<(String, Score)>,
) -> Result<()> {
    models_trained_note(setup, report, 1.0);
    let mut rows = Vec::new();
    let mut series = vec![
        Series {
            name: "strict clean %".into(),
            points: Vec::new(),
        },
        Series {
            name: "isaac %".into(),
            points: Vec::new(),
        },
        Series {
            name: "strict %".into(),
            points: Vec::new(),
        },
        Series {
            name: "fingertip-only %".into(),
            points: Vec::new(),
        },
    ];
    let mut contacts = Series {
        name: "contacts".into(),
        points: Vec::new(),
    };
    for &lambda in &setup.lambdas {
        let s = cached_score(
            setup,
            ModelKind::Gagrasp,
            1.0,
            &setup.scoring.guided(lambda),
        )?;
        rows.push(score_row(&format!("lambda={lambda}"), &s));
        series[0].points.push((lambda, 100.0 * s.strict_clean()));
        series[1].points.push((lambda, 100.0 * s.isaac()));
        series[2].points.push((lambda, 100.0 * s.strict()));
        if let Some(f) = s.fingertip_share() {
            series[3].points.push((lambda, 100.0 * f));
        }
        if let Some(c) = s.contacts() {
            contacts.points.push((lambda, c));
        }
        scores.push((format!("lambda={lambda}"), s));
    }
    report.table(&SCORE_HEADER, &rows);
    Chart {
        title: "GAGrasp: lambda sweep".into(),
        x_label: "guidance weight lambda".into(),
        y_label: "%".into(),
        series,
        lines: true,
        y_range: Some((0.0, 100.0)),
        log_x: false,
    }
    .write_png(&setup.out.join("lambda-sweep.png"))?;
    Chart {
        title: "GAGrasp: contacts against lambda".into(),
        x_label: "guidance weight lambda".into(),
        y_label: "links in contact".into(),
        series: vec![contacts],
        lines: true,
        y_range: None,
        log_x: false,
    }
    .write_png(&setup.out.join("lambda-sweep-contacts.png"))?;
    report.image(
        "lambda-sweep.png",
        "success and fingertip-only share against lambda",
    );
    report.image("lambda-sweep-contacts.png", "contact count against lambda");
    Ok(())
}

fn params(setup: &Setup, report: &mut Report) -> Result<()> {
    let probes = setup
        .models
        .iter()
        .filter(|&&m| m != ModelKind::TrainingGrasps)
        .map(|&m| Ok((m.name(), (setup.hooks.probe)(m, &setup.store)?)))
        .collect::<Result<Vec<_>>>()?;
    let rows: Vec<Vec<String>> = probes
        .iter()
        .map(|(name, probe)| {
            vec![
                name.to_string(),
                format!("{:.3}", probe.parameters as f64 / 1e6),
                format!("{:.3}", probe.seconds_per_update),
                format!("{:.0}", probe.grasps_per_second),
                format!("{:.0}", probe.peak_rss_mib),
            ]
        })
        .collect();
    report.line("Each model measured in a fresh process (`gagrasp experiment params` re-runs itself per model): a few training updates on the training split, batches of 4 objects x 16 grasps.");
    report.table(
        &[
            "model",
            "parameters (M)",
            "s / update",
            "grasps / s",
            "peak RSS (MiB)",
        ],
        &rows,
    );
    params_bars(setup, report, &probes)
}

/// Writes `OUT/params.png` (and links it from `report`): each model's parameters, time per update
/// and peak memory as multiples of the first model's, so that one axis carries all three.
fn params_bars(setup: &Setup, report: &mut Report, probes: &[(&str, Probe)]) -> Result<()> {
    let Some((first, base)) = probes.first() else {
        return Ok(());
    };
    let measure = |name: &str, value: fn(&Probe) -> f64| Measure {
        name: name.into(),
        values: probes.iter().map(|(_, p)| value(p) / value(base)).collect(),
    };
    let measures = vec![
        measure("parameters", |p| p.parameters as f64),
        measure("s / update", |p| p.seconds_per_update),
        measure("peak RSS", |p| p.peak_rss_mib),
    ];
    let largest = measures
        .iter()
        .flat_map(|m| m.values.iter().copied())
        .filter(|v| v.is_finite())
        .fold(1.0, f64::max);
    BarChart {
        title: "Model size, training time and memory".into(),
        value_label: format!("multiple of {first}"),
        rows: probes.iter().map(|(name, _)| name.to_string()).collect(),
        measures,
        range: (0.0, 1.1 * largest),
    }
    .write_png(&setup.out.join("params.png"))?;
    report.image(
        "params.png",
        "size, time per update and peak memory per model",
    );
    Ok(())
}

fn object_size(
    setup: &Setup,
    report: &mut Report,
    scores: &mut Vec<(String, Score)>,
) -> Result<()> {
    let (lo, hi) = split_diagonal_range(&setup.store.data, &setup.store.meshes, "train")?;
    report.line(&format!(
        "The training objects' bounding-box diagonals span {:.1} to {:.1} cm. Scale factors other than 1 score the same objects scaled about their origin (named `NAME xS`), to see how success falls off towards and beyond the ends of that range: the models are trained on real sizes only, and nothing in them is scale-invariant (GAGrasp normalises every object by one fixed length, and a hand has one size). `gagrasp sample` warns when an object lies outside the training range.",
        100.0 * lo,
        100.0 * hi
    ));
    models_trained_note(setup, report, 1.0);
    let cache = setup.store.runs.join("decomposition");
    let mut sets: Vec<(f64, Vec<TestObject>)> = Vec::new();
    for &factor in &setup.scales {
        let objects = if factor == 1.0 {
            Vec::new()
        } else {
            setup
                .objects
                .iter()
                .map(|o| o.scaled(factor, &cache))
                .collect::<Result<Vec<_>>>()?
        };
        sets.push((factor, objects));
    }
    let mut series = Vec::new();
    let mut rows = Vec::new();
    let mut summary = Vec::new();
    for &m in &setup.models {
        let mut points = Vec::new();
        for (factor, scaled) in &sets {
            let objects = if *factor == 1.0 {
                &setup.objects
            } else {
                scaled
            };
            let s = cached_score_on(setup, objects, m, 1.0, &setup.scoring)?;
            points.extend(
                s.per_object
                    .iter()
                    .map(|o| (100.0 * o.diagonal_m, 100.0 * o.strict_clean)),
            );
            for o in &s.per_object {
                rows.push(vec![
                    m.name().to_string(),
                    o.object.clone(),
                    format!("{:.1}", 100.0 * o.diagonal_m),
                    pct(o.strict_clean),
                    pct(o.isaac_clean),
                    pct(o.strict),
                    pct(o.isaac),
                ]);
            }
            let diagonals = s.per_object.iter().map(|o| o.diagonal_m);
            let (dmin, dmax) =
                diagonals.fold((f64::INFINITY, 0.0f64), |(a, b), d| (a.min(d), b.max(d)));
            summary.push(vec![
                m.name().to_string(),
                format!("{factor}"),
                format!("{:.1} - {:.1}", 100.0 * dmin, 100.0 * dmax),
                pct(s.strict_clean()),
                pct(s.isaac_clean()),
                pct(s.strict()),
                pct(s.isaac()),
                opt(s.penetration(), 1),
                opt(s.diversity(), 3),
            ]);
            let label = if *factor == 1.0 {
                m.name().to_string()
            } else {
                format!("{} x{factor}", m.name())
            };
            scores.push((label, s));
        }
        series.push(Series {
            name: m.name().into(),
            points,
        });
    }
    report.table(
        &[
            "model",
            "scale",
            "bbox diagonals (cm)",
            "strict clean %",
            "isaac clean %",
            "strict %",
            "isaac %",
            "penetration (mm)",
            "diversity (rad)",
        ],
        &summary,
    );
    report.table(
        &[
            "model",
            "object",
            "bbox diagonal (cm)",
            "strict clean %",
            "isaac clean %",
            "strict %",
            "isaac %",
        ],
        &rows,
    );
    Chart {
        title: "Success against object size".into(),
        x_label: "bounding-box diagonal (cm)".into(),
        y_label: "clean strict success (%)".into(),
        series,
        lines: false,
        y_range: Some((0.0, 100.0)),
        log_x: false,
    }
    .write_png(&setup.out.join("object-size.png"))?;
    report.image(
        "object-size.png",
        "per-object clean strict success against bounding-box diagonal",
    );
    Ok(())
}
