//! Mesh loading, validation and watertightness.

use std::fs;
use std::path::PathBuf;

use geom::{
    load_mesh, load_mesh_with, primitives, write_binary_stl, GeomError, Mesh, MeshValidation,
};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("geom-test-{}", std::process::id()));
    fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

const TETRA_OBJ: &str =
    "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

#[test]
fn binary_stl_round_trip() {
    let mesh = primitives::box_mesh([0.01, 0.02, 0.03]).unwrap();
    let path = tmp("box.stl");
    write_binary_stl(&path, &mesh).unwrap();
    let back = load_mesh(&path).unwrap();
    assert_eq!(back.triangles().len(), 12);
    assert!((back.area() - mesh.area()).abs() < 1e-9);
    assert!((back.volume() - 0.02 * 0.04 * 0.06).abs() < 1e-9);
    assert!(back.is_watertight(), "{:?}", back.watertightness());
}

#[test]
fn ascii_stl_obj_and_ply_load() {
    let stl = tmp("tri.stl");
    fs::write(
        &stl,
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\nendloop\nendfacet\nendsolid t\n",
    )
    .unwrap();
    let m = load_mesh(&stl).unwrap();
    assert_eq!(m.triangles().len(), 1);
    assert!((m.area() - 0.005).abs() < 1e-9);
    assert!(!m.is_watertight());

    let obj = tmp("tetra.obj");
    fs::write(&obj, TETRA_OBJ).unwrap();
    let t = load_mesh(&obj).unwrap();
    assert_eq!(t.triangles().len(), 4);
    assert!(t.is_watertight());
    assert!((t.volume() - 0.001 / 6.0).abs() < 1e-9);

    let ply = tmp("quad.ply");
    fs::write(
        &ply,
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n",
    )
    .unwrap();
    let q = load_mesh(&ply).unwrap();
    assert_eq!(q.triangles().len(), 2);
    assert!((q.area() - 1.0).abs() < 1e-12);
}

fn expect_err(path: &PathBuf, contents: &[u8]) -> GeomError {
    fs::write(path, contents).unwrap();
    let e = load_mesh(path).unwrap_err();
    assert!(
        e.to_string().contains(&path.display().to_string()),
        "error does not name the file: {e}"
    );
    e
}

#[test]
fn bad_files_give_errors_naming_file_and_fault() {
    let mesh = primitives::box_mesh([0.01; 3]).unwrap();
    let good = tmp("good.stl");
    write_binary_stl(&good, &mesh).unwrap();
    let bytes = fs::read(&good).unwrap();

    let e = expect_err(&tmp("truncated.stl"), &bytes[..bytes.len() - 7]);
    assert!(e.to_string().contains("truncated"), "{e}");
    let e = expect_err(&tmp("short.stl"), b"xyz");
    assert!(e.to_string().contains("header"), "{e}");
    let e = expect_err(&tmp("magic.ply"), b"not a ply file\n");
    assert!(matches!(e, GeomError::Malformed { .. }), "{e}");
    let e = expect_err(&tmp("nan.obj"), b"v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    assert!(matches!(e, GeomError::NonFinite { index: 0, .. }), "{e}");
    let e = expect_err(&tmp("empty.obj"), b"# nothing\n");
    assert!(matches!(e, GeomError::Empty { .. }), "{e}");
    let e = expect_err(&tmp("mm.obj"), b"v 0 0 0\nv 100 0 0\nv 0 100 0\nf 1 2 3\n");
    assert!(e.to_string().contains("millimetres"), "{e}");
    let e = expect_err(&tmp("bad_index.ply"),
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
    assert!(
        matches!(e, GeomError::IndexOutOfRange { vertex: 7, .. }),
        "{e}"
    );
    let e = expect_err(&tmp("mesh.xyz"), b"");
    assert!(matches!(e, GeomError::UnsupportedFormat { .. }), "{e}");
    let missing = tmp("does_not_exist.stl");
    let e = load_mesh(&missing).unwrap_err();
    assert!(matches!(e, GeomError::Io { .. }) && e.to_string().contains("does_not_exist"));
}

#[test]
fn degenerate_triangles_dropped_or_rejected() {
    let path = tmp("degenerate.obj");
    fs::write(&path, format!("{TETRA_OBJ}f 1 1 2\nf 1 2 2\n")).unwrap();
    let m = load_mesh(&path).unwrap();
    assert_eq!(m.triangles().len(), 4);
    assert_eq!(m.report().dropped_degenerate, 2);
    let e = load_mesh_with(&path, &MeshValidation::strict()).unwrap_err();
    assert!(
        matches!(
            e,
            GeomError::Degenerate {
                count: 2,
                total: 6,
                first: 4,
                ..
            }
        ),
        "{e}"
    );
    let all = Mesh::new(
        "flat",
        vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
        vec![[0, 1, 2]],
    );
    assert!(matches!(all, Err(GeomError::Degenerate { .. })));
}

#[test]
fn watertightness_detects_holes_and_flips() {
    let b = primitives::box_mesh([0.05; 3]).unwrap();
    assert!(b.is_watertight());
    let open = Mesh::new("open", b.vertices().to_vec(), b.triangles()[2..].to_vec()).unwrap();
    assert_eq!(open.watertightness().boundary_edges, 4);
    let mut tris = b.triangles().to_vec();
    tris[0] = [tris[0][0], tris[0][2], tris[0][1]];
    let flipped = Mesh::new("flip", b.vertices().to_vec(), tris).unwrap();
    assert!(flipped.watertightness().inconsistent_edges > 0);
    for m in [
        primitives::sphere_mesh(0.05, 32).unwrap(),
        primitives::cylinder_mesh(0.02, 0.1, 24).unwrap(),
        primitives::capsule_mesh(0.01, 0.04, 16).unwrap(),
    ] {
        assert!(m.is_watertight(), "{}: {:?}", m.name(), m.watertightness());
        assert!(m.volume() > 0.0, "{} is inside out", m.name());
    }
}

/// The 56 MultiDex meshes load, and watertightness agrees with ../shared/data/reference/objects_table.md.
#[test]
fn multidex_meshes_load_with_table_watertightness() {
    let Some(data) = geom::shared_data_dir() else {
        println!("skipped: ../shared not found");
        return;
    };
    let table = fs::read_to_string(data.join("reference/objects_table.md")).unwrap();
    let mut checked = 0;
    for line in table
        .lines()
        .filter(|l| l.starts_with("| contactdb+") || l.starts_with("| ycb+"))
    {
        let cols: Vec<&str> = line.split('|').map(str::trim).collect();
        if cols[3] == "MISSING" {
            continue;
        }
        let (set, name) = cols[1].split_once('+').unwrap();
        let path = data.join(format!("multidex/objects/{set}/{name}/{name}.stl"));
        let mesh = load_mesh(&path).unwrap();
        let faces: usize = cols[5].parse().unwrap();
        assert_eq!(
            mesh.triangles().len() + mesh.report().dropped_degenerate,
            faces,
            "{name}"
        );
        assert_eq!(
            mesh.is_watertight(),
            cols[6] == "True",
            "{set}+{name}: {:?}",
            mesh.watertightness()
        );
        checked += 1;
    }
    assert_eq!(checked, 56);
}
