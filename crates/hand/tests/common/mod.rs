//! Shared helpers for the hand tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// `../shared/data`, or None (the caller prints the skip notice and returns).
pub fn shared() -> Option<PathBuf> {
    let d = geom::shared_data_dir();
    if d.is_none() {
        println!("skipped: ../shared not found");
    }
    d
}

pub fn fk_reference(data: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(data.join("reference/fk_reference.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

pub fn vec_of(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

pub fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hand-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The URDF hand from ../shared (sr_grasp_description, Y-up meshes).
pub fn shared_urdf_hand(data: &std::path::Path) -> hand::HandModel {
    let options = hand::HandOptions {
        mesh_axes: hand::MeshAxes::YUp,
        ..hand::HandOptions::default()
    };
    hand::HandModel::from_urdf_file(
        data.join("shadowhand/sr_grasp_description/urdf/shadowhand.urdf"),
        &options,
    )
    .unwrap()
}
