//! `gagrasp view`: an offline HTML viewer of grasps on an object (with evaluation results when a report
//! is given), and optionally a PNG picture of one grasp.

use anyhow::{bail, Context};
use serde_json::Value;
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::output::write_atomically;
use geom::check_output_path;

/// Options of `gagrasp view`.
#[derive(clap::Args)]
pub struct Args {
    /// Grasp file (.json, .npz, .npy or MultiDex .pt).
    #[arg(long)]
    grasps: PathBuf,
    /// Object mesh (STL, OBJ or PLY, metres, the grasps' object frame).
    #[arg(long)]
    object: PathBuf,
    /// Output HTML page (self-contained, works offline; written atomically, its directory must exist).
    #[arg(long)]
    out: PathBuf,
    /// Evaluation report of the same grasp file (`gagrasp eval --json`): success, penetration and
    /// contacts shown per grasp.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Also write a PNG picture of grasp --index.
    #[arg(long)]
    png: Option<PathBuf>,
    /// The grasp (its position in the file) drawn by --png; default the first one shown.
    #[arg(long)]
    index: Option<usize>,
    /// The object whose grasps to show when the file names several (default: the name matching the
    /// mesh's file name, e.g. contactdb+apple for apple.stl).
    #[arg(long)]
    object_name: Option<String>,
    /// A URDF hand instead of the built-in ShadowHand.
    #[arg(long)]
    hand: Option<PathBuf>,
    /// Show at most this many grasps (the first ones of the file).
    #[arg(long, default_value_t = 64)]
    max_grasps: usize,
    /// PNG width in pixels.
    #[arg(long, default_value_t = 1200)]
    width: u32,
    /// PNG height in pixels.
    #[arg(long, default_value_t = 900)]
    height: u32,
}

/// Builds the page (and the picture), then writes them; nothing is written when any input is bad.
pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    if args.max_grasps == 0 {
        bail!("--max-grasps must be at least 1");
    }
    check_output_path(&args.out)?;
    if let Some(png) = &args.png {
        check_output_path(png)?;
    }
    let hand = sim::job::load_hand(args.hand.as_deref())?;
    let set = sim::grasp_input::read_grasps(&args.grasps, &hand)?;
    if set.grasps.is_empty() {
        bail!("{}: the file holds no grasps", args.grasps.display());
    }
    let selected = select_object(args, &set.objects)?;
    let object = geom::load_mesh(&args.object)?;
    let info = match &args.report {
        Some(path) => read_report(path, set.grasps.len())?,
        None => HashMap::new(),
    };
    let shown: Vec<viz::ViewerGrasp> = selected
        .iter()
        .take(args.max_grasps)
        .map(|&i| viz::ViewerGrasp {
            index: i,
            values: set.grasps[i].clone(),
            info: info.get(&i).cloned(),
        })
        .collect();
    let degenerate: Vec<usize> = shown
        .iter()
        .filter(|g| {
            g.values.len() < 9
                || [&g.values[3..6], &g.values[6..9]].iter().any(|c| {
                    let n = c.iter().map(|v| v * v).sum::<f64>().sqrt();
                    n.is_nan() || n < sim::evaluator::MIN_ROT6D_NORM
                })
        })
        .map(|g| g.index)
        .collect();
    if let Some(first) = degenerate.first() {
        eprintln!(
            "warning: {} grasp(s) (first: {first}) have no rotation (a 6D column of norm ~0 or a short row): their hand is not drawn",
            degenerate.len()
        );
    }
    let label = set.objects[selected[0]]
        .clone()
        .unwrap_or_else(|| file_label(&args.object));
    let title = format!(
        "{label}: {} of {} grasps from {}",
        shown.len(),
        selected.len(),
        file_label(&args.grasps)
    );
    let page = viz::viewer_html(&title, &object, &hand, &shown)
        .with_context(|| args.grasps.display().to_string())?;
    let picture = match &args.png {
        Some(path) => {
            let k = args.index.unwrap_or(selected[0]);
            if !selected.contains(&k) {
                bail!(
                    "--index {k}: {} has no grasp {k} of {label} (it has {} grasps{})",
                    args.grasps.display(),
                    set.grasps.len(),
                    if selected.len() < set.grasps.len() {
                        format!(", {} of them of {label}", selected.len())
                    } else {
                        String::new()
                    }
                );
            }
            let options = viz::RenderOptions {
                width: args.width,
                height: args.height,
                ..viz::RenderOptions::default()
            };
            let image =
                viz::render_grasp(&object, &hand, &set.grasps[k], viz::View::Auto, &options)
                    .with_context(|| format!("{}: grasp {k}", args.grasps.display()))?;
            Some((path, k, image.to_png()?))
        }
        None => {
            if let Some(k) = args.index {
                bail!("--index {k} needs --png (it selects the grasp of the picture)");
            }
            None
        }
    };
    write_atomically(&args.out, page.as_bytes())?;
    println!(
        "viewer: {} grasps of {label} -> {} ({:.0} kB)",
        shown.len(),
        args.out.display(),
        page.len() as f64 / 1e3
    );
    if let Some((path, k, bytes)) = picture {
        write_atomically(path, &bytes)?;
        println!(
            "picture: grasp {k} -> {} ({}x{})",
            path.display(),
            args.width,
            args.height
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Positions of the grasps of the object to show: all when the file names at most one object, else
/// those of `--object-name` or of the name matching the mesh's file stem.
fn select_object(args: &Args, objects: &[Option<String>]) -> anyhow::Result<Vec<usize>> {
    let names: BTreeSet<&str> = objects.iter().flatten().map(String::as_str).collect();
    let listed = || names.iter().copied().collect::<Vec<_>>().join(", ");
    let wanted: Box<dyn Fn(&str) -> bool> = match (&args.object_name, names.len()) {
        (Some(name), _) => {
            if !names.contains(name.as_str()) {
                bail!(
                    "{}: no grasp of object {name:?} (the file names {})",
                    args.grasps.display(),
                    if names.is_empty() {
                        "no objects".to_string()
                    } else {
                        listed()
                    }
                );
            }
            Box::new(move |n: &str| n == name)
        }
        (None, 0 | 1) => return Ok((0..objects.len()).collect()),
        (None, _) => {
            let stem = args
                .object
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            Box::new(move |n: &str| n == stem || n.split_once('+').is_some_and(|(_, o)| o == stem))
        }
    };
    let selected: Vec<usize> = objects
        .iter()
        .enumerate()
        .filter(|(_, n)| n.as_deref().is_some_and(&wanted))
        .map(|(i, _)| i)
        .collect();
    if selected.is_empty() {
        bail!(
            "{} names {} objects ({}) and none matches the mesh {}; choose one with --object-name",
            args.grasps.display(),
            names.len(),
            listed(),
            args.object.display()
        );
    }
    Ok(selected)
}

/// Per grasp index, what the evaluation report says; the report must cover exactly `grasps` grasps.
fn read_report(path: &Path, grasps: usize) -> anyhow::Result<HashMap<usize, viz::GraspInfo>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read the evaluation report", path.display()))?;
    let root: Value =
        serde_json::from_str(&text).with_context(|| format!("{}: invalid JSON", path.display()))?;
    let rows = root
        .get("per_grasp")
        .and_then(Value::as_array)
        .with_context(|| {
            format!(
                "{}: no \"per_grasp\" array (expected a report of gagrasp eval --json)",
                path.display()
            )
        })?;
    if rows.len() != grasps {
        bail!(
            "{}: the report covers {} grasps, the grasp file holds {grasps}",
            path.display(),
            rows.len()
        );
    }
    let mut out = HashMap::new();
    for (k, row) in rows.iter().enumerate() {
        let index = row
            .get("index")
            .and_then(Value::as_u64)
            .map(|i| i as usize)
            .filter(|&i| i < grasps)
            .with_context(|| {
                format!(
                    "{}: per_grasp[{k}] has no \"index\" below {grasps}",
                    path.display()
                )
            })?;
        let error = row.get("error").and_then(Value::as_str).map(str::to_string);
        out.insert(
            index,
            viz::GraspInfo {
                success: row.get("success").and_then(Value::as_bool),
                penetration_mm: row.get("penetration_mm").and_then(Value::as_f64),
                contacts: row
                    .get("contacts")
                    .and_then(Value::as_u64)
                    .filter(|_| error.is_none())
                    .map(|c| c as usize),
                error,
            },
        );
    }
    Ok(out)
}

fn file_label(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}
