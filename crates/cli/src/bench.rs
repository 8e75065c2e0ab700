//! `gagrasp bench`: the user-level figures of this build on this machine, as one table of medians —
//! sampling latency for 64 grasps (ancestral on all 100 steps and the default DDIM sampler, each
//! without and with physics guidance on the default steps), the polish (the object's SDF, the
//! descent, and the `sample` default end to end against drawing only the grasps returned), the
//! physics loss and its gradient for 64 grasps, evaluator throughput in both variants, training
//! throughput of the checkpoint's model, and the process's peak resident memory. Runs on the
//! built-in object and the shipped checkpoint, so it needs no data files.

use anyhow::{bail, Context};
use hand::{GraspSet, HandModel};
use model::data::{object_cloud, RawObject};
use model::pipeline::{drawn_options, load_denoiser, polish_grasps, sample_for_mesh};
use model::progress::Silent;
use model::{Checkpoint, GraspDataset, SamplerOptions, SamplingMethod, TrainConfig, Trainer};
use serde_json::json;
use sim::{DecompositionCache, Engine, Evaluator, ObjectModel, Protocol};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use crate::demo::builtin_object;

/// Arguments of `gagrasp bench`.
#[derive(clap::Args)]
pub struct Args {
    /// Timed repetitions of each figure (the median is reported).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Grasps per batch.
    #[arg(long, default_value_t = 64)]
    n: usize,
    /// A checkpoint other than the shipped one.
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Training updates timed per repetition.
    #[arg(long, default_value_t = 3)]
    train_steps: usize,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// The median of `repeats` timings (seconds) of `f`, after one untimed warm-up.
fn median_s(repeats: usize, mut f: impl FnMut() -> anyhow::Result<()>) -> anyhow::Result<f64> {
    f()?;
    let mut t = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let start = Instant::now();
        f()?;
        t.push(start.elapsed().as_secs_f64());
    }
    t.sort_by(f64::total_cmp);
    Ok(t[t.len() / 2])
}

/// Runs the benchmarks.
pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    if args.repeats == 0 || args.n == 0 || args.train_steps == 0 {
        bail!("--repeats, --n and --train-steps must be at least 1");
    }
    let path = match &args.checkpoint {
        Some(c) => c.clone(),
        None => crate::shipped::checkpoint()?,
    };
    let ckpt = Checkpoint::open(&path).with_context(|| {
        format!(
            "no checkpoint at {} (pass --checkpoint DIR)",
            path.display()
        )
    })?;
    let hand = Arc::new(HandModel::shadowhand()?);
    let net = load_denoiser(&ckpt, hand.clone())?;
    let (mesh, name) = builtin_object()?;
    let mut rows: Vec<(String, f64, String)> = Vec::new();

    let defaults = SamplerOptions {
        n: args.n,
        seed: args.seed,
        ..SamplerOptions::default()
    };
    let guided = SamplerOptions {
        guidance: 1.0,
        ..defaults
    };
    let last = guided.guidance_last.unwrap_or(usize::MAX);
    let method = match defaults.method {
        SamplingMethod::Ddim { steps, .. } => format!("DDIM {steps} steps"),
        SamplingMethod::Ancestral => "ancestral".to_string(),
    };
    let ancestral = |o: &SamplerOptions| SamplerOptions {
        method: SamplingMethod::Ancestral,
        ..*o
    };
    let samplers = [
        ("no guidance".to_string(), ancestral(&defaults)),
        (format!("guidance on last {last} steps"), ancestral(&guided)),
        (format!("{method}, no guidance"), defaults),
        (format!("{method}, guided at t < {last}"), guided),
    ];
    // the unguided ancestral samples feed the L_phys and evaluator figures below
    let mut grasps = GraspSet::new(hand.dof());
    for (k, (label, opts)) in samplers.iter().enumerate() {
        let t = median_s(args.repeats, || {
            let sampled = sample_for_mesh(&net, &ckpt, &hand, (&mesh, &name), opts, &Silent)?;
            if k == 0 {
                grasps = sampled;
            }
            Ok(())
        })?;
        rows.push((format!("sample {} grasps, {label}", args.n), t, "s".into()));
    }
    if let Some(polish) = model::SamplerSettings::default().polish()? {
        let t = median_s(args.repeats, || {
            synth::PolishTarget::new(&mesh, &polish)?;
            Ok(())
        })?;
        rows.push((
            format!(
                "polish target of the object (SDF on {} cells, built once per object)",
                polish.sdf_resolution
            ),
            t,
            "s".into(),
        ));
        let drawn = drawn_options(&defaults, Some(&polish));
        let sampled = sample_for_mesh(&net, &ckpt, &hand, (&mesh, &name), &drawn, &Silent)?;
        let t = median_s(args.repeats, || {
            polish_grasps(&hand, &mesh, &sampled, &polish, args.seed, args.n)?;
            Ok(())
        })?;
        rows.push((
            format!(
                "polish {} grasps, keep the {} of lowest energy ({} steps, the sample default)",
                drawn.n, args.n, polish.steps
            ),
            t,
            "s".into(),
        ));
        // end to end, the default against drawing only the grasps returned (the baseline)
        let mut factors = vec![1, polish.oversample];
        factors.dedup();
        for oversample in factors {
            let polish = synth::PolishConfig {
                oversample,
                ..polish
            };
            let drawn = drawn_options(&defaults, Some(&polish));
            let t = median_s(args.repeats, || {
                let sampled = sample_for_mesh(&net, &ckpt, &hand, (&mesh, &name), &drawn, &Silent)?;
                polish_grasps(&hand, &mesh, &sampled, &polish, args.seed, args.n)?;
                Ok(())
            })?;
            rows.push((
                format!(
                    "{} grasps end to end: draw {}, polish, keep (SDF built once){}",
                    args.n,
                    drawn.n,
                    if oversample == model::SamplerSettings::default().polish_oversample {
                        ", the sample default"
                    } else {
                        ""
                    }
                ),
                t,
                "s".into(),
            ));
        }
    }

    let field = diffphys::ObjectField::from_mesh(&mesh, &diffphys::FieldOptions::default())?;
    let loss = diffphys::PhysLoss::new(&field, &hand, diffphys::PhysConfig::default())?;
    let t = median_s(args.repeats, || {
        loss.loss_and_grad_flat(grasps.as_flat())?;
        Ok(())
    })?;
    rows.push((
        format!("L_phys + gradient, {} grasps", args.n),
        1e3 * t,
        "ms".into(),
    ));

    let object = ObjectModel::new(name.clone(), mesh.clone(), &DecompositionCache::in_memory())?;
    let engines: Vec<Engine> = Engine::ALL
        .into_iter()
        .filter(|e| e.is_available())
        .collect();
    for protocol in [Protocol::Isaac, Protocol::Strict] {
        let mut rapier_rate = None;
        for &engine in &engines {
            let evaluator =
                Evaluator::new(protocol, sim::protocol::PUSH_STEPS, (*hand).clone())?.on(engine)?;
            let mut per_grasp = Vec::new();
            let t = median_s(args.repeats, || {
                per_grasp = evaluator.evaluate(&object, &grasps, 0);
                Ok(())
            })?;
            let rate = grasps.len() as f64 / t;
            let label = format!("evaluate ({}, {engine})", protocol.name());
            rows.push((format!("{label}, throughput"), rate, "grasps/s".into()));
            match rapier_rate {
                None => rapier_rate = Some(rate),
                Some(base) => rows.push((
                    format!("{label}, throughput / rapier's"),
                    rate / base,
                    "x".into(),
                )),
            }
            let report = evaluator.report(per_grasp);
            for (what, rate) in [
                ("success", report.success_rate),
                ("clean success", report.clean_success_rate),
            ] {
                rows.push((format!("{label}, {what}"), 100.0 * rate, "%".into()));
            }
        }
    }

    // training's batch shape: 4 objects (here 4 point samplings of the built-in object, so that
    // the encoder runs 4 times per update, as it does on a dataset) x 16 grasps
    let mut tc = TrainConfig::new(args.seed, 1000);
    tc.objects_per_batch = 4;
    tc.grasps_per_object = 16;
    let raw: Vec<RawObject> = (0..tc.objects_per_batch)
        .map(|k| {
            let copy = format!("{name} #{k}");
            RawObject {
                cloud: object_cloud(&mesh, &copy, ckpt.meta.model.cloud_points, args.seed),
                name: copy,
                grasps: grasps.clone(),
            }
        })
        .collect();
    let dataset = GraspDataset::new(&raw, ckpt.meta.normaliser.clone())?;
    let mut trainer = Trainer::new(&ckpt.meta.model, tc.clone(), dataset, hand.clone())?;
    let t = median_s(args.repeats, || {
        for _ in 0..args.train_steps {
            trainer.train_step()?;
        }
        Ok(())
    })?;
    let per_step = t / args.train_steps as f64;
    let batch = (tc.objects_per_batch * tc.grasps_per_object) as f64;
    rows.push((
        format!(
            "train step ({} params, {} x {} grasps)",
            trainer.parameter_count(),
            tc.objects_per_batch,
            tc.grasps_per_object
        ),
        per_step,
        "s".into(),
    ));
    rows.push((
        "training throughput".into(),
        batch / per_step,
        "grasps/s".into(),
    ));
    let rss = experiments::probe::peak_rss_mib();
    rows.push(("peak resident memory".into(), rss, "MiB".into()));

    let threads = rayon::current_num_threads();
    if args.json {
        let table: Vec<_> = rows
            .iter()
            .map(|(what, v, unit)| json!({"what": what, "median": v, "unit": unit}))
            .collect();
        let out = json!({"threads": threads, "repeats": args.repeats, "checkpoint": ckpt.dir.display().to_string(), "rows": table});
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "gagrasp bench: {} rayon threads, medians of {} runs, checkpoint {}",
            threads,
            args.repeats,
            ckpt.dir.display()
        );
        for (what, v, unit) in &rows {
            println!("{what:<55} {v:>10.3} {unit}");
        }
    }
    Ok(ExitCode::SUCCESS)
}
