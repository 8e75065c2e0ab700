//! `gagrasp demo`: the whole pipeline on a built-in object, with nothing but this repository —
//! the shipped checkpoint generates grasps for an object the project makes itself (physics
//! guidance refines them during denoising with `--guidance`), both evaluator variants score
//! them, and every output a user would want is written: grasps (JSON, NPZ, .pt), evaluation reports, a PNG and an HTML viewer.

use crate::sampling::{PolishFlags, SamplingFlags};
use anyhow::{bail, Context};
use hand::io::GraspFile;
use hand::GraspSet;
use model::pipeline::{drawn_options, load_denoiser, polish_grasps, sample_for_mesh, write_grasps};
use model::progress::Silent;
use model::Checkpoint;
use serde_json::json;
use sim::{DecompositionCache, Engine, EvalReport, Evaluator, ObjectModel, Protocol};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

/// The built-in object: an egg-shaped ellipsoid (semi-axes 3.5 x 3.0 x 4.5 cm), about the size of
/// MultiDex's apple, made by `geom::primitives` so the demo needs no data files.
const BUILTIN_RADII: [f64; 3] = [0.035, 0.030, 0.045];
const BUILTIN_NAME: &str = "builtin_egg";

/// The built-in object's mesh and name.
pub fn builtin_object() -> anyhow::Result<(geom::Mesh, String)> {
    Ok((
        geom::primitives::ellipsoid_mesh(BUILTIN_RADII, 48)?,
        BUILTIN_NAME.to_string(),
    ))
}

/// Arguments of `gagrasp demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Output directory (created if missing; its parent must exist).
    #[arg(long, default_value = "demo_out")]
    out: PathBuf,
    #[command(flatten)]
    sampling: SamplingFlags,
    #[command(flatten)]
    polish: PolishFlags,
    /// A checkpoint other than the shipped one.
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// The object to grasp instead of the built-in egg (STL/OBJ/PLY, metres).
    #[arg(long)]
    object: Option<PathBuf>,
    /// Print the summary as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// The physics engine that scores the grasps.
    #[arg(long, default_value = "rapier", value_parser = crate::choice::parser::<Engine>())]
    engine: Engine,
}

/// One phase's wall time, for the summary.
struct Timer(Vec<(&'static str, f64)>, Instant);

impl Timer {
    fn lap(&mut self, phase: &'static str) {
        self.0.push((phase, self.1.elapsed().as_secs_f64()));
        self.1 = Instant::now();
    }
}

fn spinner(message: &str, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_message(message.to_string());
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    bar
}

/// Runs the demo.
pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let opts = args.sampling.options()?;
    args.engine.check_available()?;
    let polish = args.polish.polish()?;
    let parent = match args.out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        bail!(
            "cannot create output directory {}: {} is not an existing directory",
            args.out.display(),
            parent.display()
        );
    }
    let checkpoint = match &args.checkpoint {
        Some(c) => c.clone(),
        None => crate::shipped::checkpoint()?,
    };
    let ckpt = Checkpoint::open(&checkpoint).with_context(|| {
        format!(
            "the demo needs a trained checkpoint; none at {} (pass --checkpoint DIR)",
            checkpoint.display()
        )
    })?;
    let (mesh, name) = match &args.object {
        Some(p) => (geom::load_mesh(p)?, model::pipeline::object_name(p)),
        None => builtin_object()?,
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create output directory {}", args.out.display()))?;
    let mut timer = Timer(Vec::new(), Instant::now());
    let quiet = args.json;

    let hand = Arc::new(hand::HandModel::shadowhand()?);
    let net = load_denoiser(&ckpt, hand.clone())?;
    let guided = match (opts.guidance > 0.0, opts.guidance_last) {
        (false, _) => String::new(),
        (true, Some(last)) => format!(", guidance {} on t < {last}", opts.guidance),
        (true, None) => format!(", guidance {}", opts.guidance),
    };
    let drawn = drawn_options(&opts, polish.as_ref());
    let bar = spinner(&format!("sampling {} grasps{guided}", drawn.n), quiet);
    let grasps = sample_for_mesh(&net, &ckpt, &hand, (&mesh, &name), &drawn, &Silent)?;
    bar.finish_and_clear();
    timer.lap("sample");
    let grasps = match &polish {
        Some(config) => {
            let kept = if drawn.n > opts.n {
                format!(", keeping the {} of lowest energy", opts.n)
            } else {
                String::new()
            };
            let bar = spinner(&format!("polishing ({} steps{kept})", config.steps), quiet);
            let polished = polish_grasps(&hand, &mesh, &grasps, config, opts.seed, opts.n)?;
            bar.finish_and_clear();
            timer.lap("polish");
            polished
        }
        None => grasps,
    };

    let bar = spinner("evaluating in both physics variants", quiet);
    let object = ObjectModel::new(name.clone(), mesh.clone(), &DecompositionCache::in_memory())?;
    let mut reports = Vec::new();
    for protocol in [Protocol::Isaac, Protocol::Strict] {
        let evaluator =
            Evaluator::new(protocol, sim::protocol::PUSH_STEPS, (*hand).clone())?.on(args.engine)?;
        let per_grasp = evaluator.evaluate(&object, &grasps, 0);
        reports.push(evaluator.report(per_grasp));
    }
    bar.finish_and_clear();
    timer.lap("evaluate");

    let written = write_outputs(args, &mesh, &hand, &name, &grasps, &reports)?;
    timer.lap("write");

    let summary = json!({
        "object": name,
        "checkpoint": ckpt.dir.display().to_string(),
        "n": grasps.len(),
        "guidance": opts.guidance,
        "guidance_last": opts.guidance_last,
        "polish_steps": polish.map_or(0, |p| p.steps),
        "seed": opts.seed,
        "engine": args.engine.name(),
        "max_penetration_mm": reports[1].max_penetration_mm,
        "isaac_success": reports[0].success_rate,
        "isaac_clean_success": reports[0].clean_success_rate,
        "strict_success": reports[1].success_rate,
        "strict_clean_success": reports[1].clean_success_rate,
        "diversity_rad": reports[0].diversity_rad,
        "penetration_mm": reports[0].penetration_mm,
        "contacts": reports[0].contacts,
        "seconds": timer.0.iter().map(|(k, v)| (k.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_table(&name, &grasps, &reports, &timer, &written);
    }
    Ok(ExitCode::SUCCESS)
}

fn write_outputs(
    args: &Args,
    mesh: &geom::Mesh,
    hand: &hand::HandModel,
    name: &str,
    grasps: &GraspSet,
    reports: &[EvalReport],
) -> anyhow::Result<Vec<PathBuf>> {
    let out = &args.out;
    let mut files = Vec::new();
    let object_path = out.join(format!("{name}.stl"));
    geom::write_binary_stl(&object_path, mesh)?;
    files.push(object_path);
    let sampled = write_grasps(out, hand, name, grasps)?;
    files.extend([sampled.json, sampled.pt]);
    let npz = out.join("grasps.npz");
    GraspFile::new(hand, grasps, vec![name.to_string(); grasps.len()]).write_npz(&npz)?;
    files.push(npz);
    for r in reports {
        let path = out.join(format!("eval_{}.json", r.protocol.name()));
        geom::write_atomic(&path, r.to_json().as_bytes())?;
        files.push(path);
    }
    let isaac = &reports[0];
    let shown = isaac
        .per_grasp
        .iter()
        .filter(|g| g.success)
        .min_by(|a, b| a.penetration_mm.total_cmp(&b.penetration_mm))
        .map_or(0, |g| g.index);
    let png = out.join("grasp.png");
    viz::render_grasp_png(&png, mesh, hand, &grasps[shown], 800, 600)?;
    files.push(png);
    let viewer_grasps: Vec<viz::ViewerGrasp> = grasps
        .iter()
        .zip(&isaac.per_grasp)
        .enumerate()
        .map(|(index, (g, r))| viz::ViewerGrasp {
            index,
            values: g.to_vec(),
            info: Some(viz::GraspInfo {
                success: Some(r.success),
                penetration_mm: r.penetration_mm.is_finite().then_some(r.penetration_mm),
                contacts: Some(r.contacts),
                error: r.error.clone(),
            }),
        })
        .collect();
    let html = out.join("viewer.html");
    viz::write_viewer(
        &html,
        &format!("GAGrasp demo: {} grasps on {name}", grasps.len()),
        mesh,
        hand,
        &viewer_grasps,
    )?;
    files.push(html);
    Ok(files)
}

fn print_table(
    name: &str,
    grasps: &GraspSet,
    reports: &[EvalReport],
    timer: &Timer,
    files: &[PathBuf],
) {
    let pct = |x: f64| format!("{:.1}%", 100.0 * x);
    let opt = |x: Option<f64>, unit: &str| x.map_or("-".into(), |v| format!("{v:.3}{unit}"));
    println!("GAGrasp demo on {name}: {} grasps", grasps.len());
    if let Some(strict) = reports.iter().find(|r| r.protocol == Protocol::Strict) {
        println!(
            "clean strict success {}: held under realistic physics with the hand at most {} mm inside the object",
            pct(strict.clean_success_rate),
            strict.max_penetration_mm
        );
    }
    println!(
        "{:<10} {:>9} {:>9} {:>15} {:>16} {:>9}",
        "protocol", "clean", "success", "diversity", "penetration", "contacts"
    );
    for r in reports.iter().rev() {
        println!(
            "{:<10} {:>9} {:>9} {:>15} {:>16} {:>9}",
            r.protocol.name(),
            pct(r.clean_success_rate),
            pct(r.success_rate),
            opt(r.diversity_rad, " rad"),
            opt(r.penetration_mm, " mm"),
            opt(r.contacts, "")
        );
    }
    let times: Vec<String> = timer
        .0
        .iter()
        .map(|(k, v)| format!("{k} {v:.1} s"))
        .collect();
    println!("time: {}", times.join(", "));
    println!("wrote:");
    for f in files {
        println!("  {}", f.display());
    }
}
