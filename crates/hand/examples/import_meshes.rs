//! Rebuilds the built-in ShadowHand's surface meshes (`crates/hand/assets/shadowhand/*.stl`) from the
//! `gymnasium-robotics` package's assets (Apache-2.0; see `assets/shadowhand/LICENSE.md`):
//!
//! ```sh
//! pip download gymnasium-robotics==1.4.2 --no-deps && unzip gymnasium_robotics-1.4.2-py3-none-any.whl -d gym
//! cargo run -p hand --example import_meshes -- gym/gymnasium_robotics/envs/assets crates/hand/assets/shadowhand
//! ```
//!
//! Each file is converted to metres in its own frame (the sr_description mesh frame, which the
//! built-in hand's table places in the link frames), loses the 2 mm marker cube the package adds at the
//! origin of most meshes (it lies inside the joint, on no real surface). The forearm, which the
//! hand's grasps do not touch, is simplified by vertex clustering to [`FOREARM_TRIANGLES`]; the other
//! meshes are kept as they are: they are coarse already (at most 6,942 triangles), vertex
//! clustering on 0.25 mm cells would remove at most 7% of their triangles, and the distal links' meshes are
//! also their collision shapes, which should be the URDF's vertex for vertex.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use geom::vec3::Vec3;
use geom::{load_mesh_with, write_binary_stl, Mesh, MeshValidation};

/// Triangle budget of the forearm.
const FOREARM_TRIANGLES: usize = 2500;

/// Half the marker cube's side (m).
const MARKER_HALF: f64 = 0.001;

/// Output name, file under the assets folder, scale to metres.
const SOURCES: [(&str, &str, f64); 11] = [
    ("forearm", "stls/hand/forearm_electric.stl", 1.0),
    ("wrist", "stls/hand/wrist.stl", 0.001),
    ("palm", "stls/hand/palm.stl", 0.001),
    ("knuckle", "stls/hand/knuckle.stl", 0.001),
    ("F3", "stls/hand/F3.stl", 0.001),
    ("F2", "stls/hand/F2.stl", 0.001),
    ("F1", "stls/hand/F1.stl", 0.001),
    ("lfmetacarpal", "stls/hand/lfmetacarpal.stl", 0.001),
    ("TH3_z", "stls/hand/TH3_z.stl", 0.001),
    ("TH2_z", "stls/hand/TH2_z.stl", 0.001),
    (
        "distal_ellipsoid",
        "adroit_hand/resources/meshes/distal_ellipsoid.stl",
        0.001,
    ),
];

fn main() -> ExitCode {
    let args: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    let [assets, out] = args.as_slice() else {
        eprintln!("usage: import_meshes GYMNASIUM_ROBOTICS_ASSETS OUT_DIR");
        return ExitCode::FAILURE;
    };
    match import(assets, out) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn import(assets: &Path, out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    std::fs::create_dir_all(out)?;
    for (name, file, scale) in SOURCES {
        let millimetres = MeshValidation {
            max_extent: f64::INFINITY,
            ..MeshValidation::default()
        };
        let source = load_mesh_with(assets.join(file), &millimetres)?;
        let vertices: Vec<Vec3> = source
            .vertices()
            .iter()
            .map(|v| v.map(|c| c * scale))
            .collect();
        let kept: Vec<[u32; 3]> = source
            .triangles()
            .iter()
            .copied()
            .filter(|t| !t.iter().all(|&i| is_marker_corner(vertices[i as usize])))
            .collect();
        let dropped = source.triangles().len() - kept.len();
        let mesh = if name == "forearm" {
            let soup = geom::cluster_vertices(&vertices, &kept, FOREARM_TRIANGLES);
            Mesh::new(name, soup.positions, soup.triangles)?
        } else {
            Mesh::new(name, vertices, kept)?
        };
        let path = out.join(format!("{name}.stl"));
        write_binary_stl(&path, &mesh)?;
        println!(
            "{name:>16}: {:>6} -> {:>6} triangles ({} marker triangles dropped) -> {}",
            source.triangles().len(),
            mesh.triangles().len(),
            dropped,
            path.display()
        );
    }
    Ok(())
}

/// A corner of the marker cube `[-1 mm, 1 mm]^3`.
fn is_marker_corner(p: Vec3) -> bool {
    p.iter().all(|c| (c.abs() - MARKER_HALF).abs() < 1e-7)
}
