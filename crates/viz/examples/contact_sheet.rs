//! Regenerates a contact sheet of grasps (a synthesised dataset, or the output of `gagrasp sample`
//! for several objects): a few grasps per object, one row per object.
//!
//! ```sh
//! cargo run --release -p viz --example contact_sheet -- \
//!     data/synth/grasps.json ../shared/data/multidex/objects docs/contact_sheet.png [PER_OBJECT] [OBJECTS] [COLUMNS]
//! ```
//! Reads the project's JSON grasp files (read-only; several comma-separated), takes `PER_OBJECT` grasps (default 4) spread evenly
//! over each of the first `OBJECTS` objects (default 12, in name order), renders each from the automatic
//! view and writes the sheet, `COLUMNS` tiles a row (default 8). Prints the render time per tile.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use hand::io::GraspFile;
use hand::HandModel;
use viz::{contact_sheet, render_grasp_with, HandMeshes, RenderOptions, SheetOptions, Tile, View};

/// `OBJECTS/<dataset>/<object>/<object>.stl` for `dataset+object`; for a bare `object` (as
/// `gagrasp sample` names it), the first dataset folder that has it.
fn mesh_path(objects: &Path, name: &str) -> Result<PathBuf, Box<dyn std::error::Error>> {
    let file = |dataset: &Path, object: &str| dataset.join(object).join(format!("{object}.stl"));
    if let Some((dataset, object)) = name.split_once('+') {
        return Ok(file(&objects.join(dataset), object));
    }
    let mut datasets: Vec<PathBuf> = std::fs::read_dir(objects)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    datasets.sort();
    datasets
        .iter()
        .map(|d| file(d, name))
        .find(|p| p.is_file())
        .ok_or_else(|| format!("no mesh for {name} under {}", objects.display()).into())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        return Err(
            "usage: contact_sheet GRASPS.json[,MORE.json...] OBJECTS_DIR OUT.png [PER_OBJECT] [OBJECTS] [COLUMNS]".into(),
        );
    }
    let per_object: usize = args.get(3).map_or(Ok(4), |s| s.parse())?;
    let max_objects: usize = args.get(4).map_or(Ok(12), |s| s.parse())?;
    let columns: usize = args.get(5).map_or(Ok(8), |s| s.parse())?;
    let hand = HandModel::shadowhand()?;
    let mut grasps = hand::GraspSet::new(hand.dof());
    let mut objects = Vec::new();
    for path in args[0].split(',') {
        let file = GraspFile::read(path)?;
        grasps.extend(&file.grasps_for(&hand, path)?)?;
        objects.extend(file.objects);
    }
    let mut by_object: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, name) in objects.iter().enumerate() {
        by_object.entry(name).or_default().push(i);
    }
    let meshes = HandMeshes::new(&hand, None)?;
    let options = RenderOptions {
        width: 320,
        height: 240,
        ..RenderOptions::default()
    };
    let mut tiles = Vec::new();
    let start = Instant::now();
    for (name, indices) in by_object.iter().take(max_objects) {
        let object = geom::load_mesh(mesh_path(Path::new(&args[1]), name)?)?;
        let short = name.split_once('+').map_or(*name, |(_, o)| o);
        for k in 0..per_object.min(indices.len()) {
            let i = indices[k * indices.len() / per_object];
            let image =
                render_grasp_with(&object, &hand, &meshes, &grasps[i], View::Auto, &options)?;
            tiles.push(Tile {
                image,
                label: format!("{short} {i}"),
            });
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    let sheet = contact_sheet(
        &tiles,
        &SheetOptions {
            columns,
            ..SheetOptions::default()
        },
    )?;
    sheet.write_png(Path::new(&args[2]))?;
    println!(
        "{} tiles ({} objects) in {elapsed:.2} s ({:.1} ms per tile, mesh loading included) -> {}",
        tiles.len(),
        by_object.len().min(max_objects),
        1e3 * elapsed / tiles.len().max(1) as f64,
        args[2]
    );
    Ok(())
}
