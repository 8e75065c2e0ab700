//! Shared test fixtures: real MultiDex meshes and grasps from ../shared/data.

#![allow(dead_code)]

use std::path::PathBuf;

use diffphys::{FieldOptions, ObjectField};
use hand::{Grasp, HandModel, HandOptions};

/// `../shared/data`, or `None` after printing "skipped".
pub fn data(test: &str) -> Option<PathBuf> {
    let d = geom::shared_data_dir();
    if d.is_none() {
        println!("skipped {test}: ../shared/data not found");
    }
    d
}

pub fn object(data: &std::path::Path, name: &str, resolution: usize) -> ObjectField {
    let mesh = geom::load_mesh(data.join(format!("multidex/objects/contactdb/{name}/{name}.stl")))
        .expect("mesh loads");
    ObjectField::from_mesh(
        &mesh,
        &FieldOptions {
            resolution,
            padding: 0.03,
        },
    )
    .expect("field builds")
}

pub fn hand(points_per_link: usize) -> HandModel {
    HandModel::shadowhand_with(&HandOptions {
        points_per_link,
        ..HandOptions::default()
    })
    .expect("built-in hand")
}

/// The real MultiDex grasp on contactdb+alarm_clock from fk_reference.json.
pub fn multidex_alarm_clock(data: &std::path::Path) -> Grasp {
    let text = std::fs::read_to_string(data.join("reference/fk_reference.json")).expect("read");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let q: Vec<f64> = v["real_multidex_sample"]["q33"]
        .as_array()
        .expect("q33")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect();
    Grasp::from_slice(&q, 24).expect("33 values")
}

/// The first `n` GenDexGrasp apple grasps (apple_final_q.csv).
pub fn apple_grasps(data: &std::path::Path, n: usize) -> Vec<Grasp> {
    let csv =
        std::fs::read_to_string(data.join("reference/gendexgrasp_apple_grasps/apple_final_q.csv"))
            .expect("read csv");
    csv.lines()
        .skip(1)
        .take(n)
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .skip(3)
                .map(|x| x.parse().expect("number"))
                .collect();
            Grasp::from_slice(&v, 24).expect("33 values")
        })
        .collect()
}
