//! Regenerates a contact sheet of a synthesised dataset: a few grasps per object, one row per object.
//!
//! ```sh
//! cargo run --release -p viz --example contact_sheet -- \
//!     data/synth/grasps.json ../shared/data/multidex/objects docs/contact_sheet.png [PER_OBJECT] [OBJECTS] [COLUMNS]
//! ```
//! Reads the project's JSON grasp file (read-only), takes `PER_OBJECT` grasps (default 4) spread evenly
//! over each of the first `OBJECTS` objects (default 12, in name order), renders each from the automatic
//! view and writes the sheet, `COLUMNS` tiles a row (default 8). Prints the render time per tile.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use hand::io::GraspFile;
use hand::HandModel;
use viz::{contact_sheet, render_grasp_with, HandMeshes, RenderOptions, SheetOptions, Tile, View};

fn mesh_path(objects: &Path, name: &str) -> PathBuf {
    let (dataset, object) = name.split_once('+').unwrap_or(("", name));
    objects
        .join(dataset)
        .join(object)
        .join(format!("{object}.stl"))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        return Err(
            "usage: contact_sheet GRASPS.json OBJECTS_DIR OUT.png [PER_OBJECT] [OBJECTS]".into(),
        );
    }
    let per_object: usize = args.get(3).map_or(Ok(4), |s| s.parse())?;
    let max_objects: usize = args.get(4).map_or(Ok(12), |s| s.parse())?;
    let columns: usize = args.get(5).map_or(Ok(8), |s| s.parse())?;
    let hand = HandModel::shadowhand()?;
    let file = GraspFile::read(&args[0])?;
    let grasps = file.grasps_for(&hand, &args[0])?;
    let mut by_object: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, name) in file.objects.iter().enumerate() {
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
        let object = geom::load_mesh(mesh_path(Path::new(&args[1]), name))?;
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
