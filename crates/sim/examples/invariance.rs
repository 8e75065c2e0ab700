//! How far the evaluator's verdicts depend on where the scene sits and on rounding: the first N
//! GenDexGrasp apple grasps and the first N synthesised training grasps on the apple, both variants,
//! each compared grasp by grasp with the canonical scene after moving mesh and grasps together
//! (translations, a quarter turn about z, a random rotation of the cube group plus a 2 m shift), after
//! rounding the grasps to f32, after a 1e-9 m shift of the root, and after a shift by one step of
//! the evaluation grid (0.1 mm), which measures how chaotic the test itself is.
//! Needs ../shared/data. `cargo run --release -p sim --example invariance [-- N]`.

mod common;

use std::time::Instant;

use hand::pose::axis_angle;
use hand::Pose;
use sim::job::{load_hand, multidex_mesh_path};
use sim::object::{DecompositionCache, ObjectModel};
use sim::protocol::Protocol;
use sim::report::GraspReport;
use sim::Evaluator;

const APPLE: &str = "contactdb+apple";

struct Case {
    name: &'static str,
    motion: Pose,
    edit: fn(&[f64]) -> Vec<f64>,
}

fn same(g: &[f64]) -> Vec<f64> {
    g.to_vec()
}
fn rounded(g: &[f64]) -> Vec<f64> {
    g.iter().map(|&v| v as f32 as f64).collect()
}
fn nudged(g: &[f64]) -> Vec<f64> {
    let mut g = g.to_vec();
    g[0] += 1e-9;
    g
}

/// One grid step of the root translation (`sim::grid::TRANSLATION_STEP`) along x.
fn one_step(g: &[f64]) -> Vec<f64> {
    let mut g = g.to_vec();
    g[0] += sim::grid::TRANSLATION_STEP;
    g
}

fn cases() -> Vec<Case> {
    let shift = |t: [f64; 3]| Pose {
        rotation: hand::pose::IDENTITY,
        translation: t,
    };
    let quarter = Pose {
        rotation: axis_angle([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2),
        translation: [0.0; 3],
    };
    // a cube-group rotation: x -> y -> z -> x, composed with a half turn about x
    let cube = Pose {
        rotation: [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
        translation: [1.3, -0.7, 1.9],
    };
    vec![
        Case {
            name: "shift 0.3 m x",
            motion: shift([0.3, 0.0, 0.0]),
            edit: same,
        },
        Case {
            name: "shift (1,1,1) m",
            motion: shift([1.0, 1.0, 1.0]),
            edit: same,
        },
        Case {
            name: "quarter turn z",
            motion: quarter,
            edit: same,
        },
        Case {
            name: "cube rotation + 2 m",
            motion: cube,
            edit: same,
        },
        Case {
            name: "f32 grasps",
            motion: Pose::IDENTITY,
            edit: rounded,
        },
        Case {
            name: "+1e-9 m root",
            motion: Pose::IDENTITY,
            edit: nudged,
        },
        Case {
            name: "+0.1 mm root (1 step)",
            motion: Pose::IDENTITY,
            edit: one_step,
        },
    ]
}

fn evaluate(
    ev: &Evaluator,
    mesh: &geom::Mesh,
    grasps: &[Vec<f64>],
    motion: &Pose,
) -> Result<Vec<GraspReport>, Box<dyn std::error::Error>> {
    let moved_mesh = mesh.map_vertices(&geom::MeshValidation::default(), |v| motion.apply(v))?;
    let object = ObjectModel::new(APPLE, moved_mesh, &DecompositionCache::in_memory())?;
    let grasps: Vec<Vec<f64>> = grasps.iter().map(|g| motion.carry_grasp(g)).collect();
    Ok(ev.evaluate(&object, &grasps, 0))
}

fn compare(base: &[GraspReport], other: &[GraspReport]) -> (usize, f64) {
    let agree = base
        .iter()
        .zip(other)
        .filter(|(a, b)| a.success == b.success)
        .count();
    let pen = base
        .iter()
        .zip(other)
        .map(|(a, b)| (a.penetration_mm - b.penetration_mm).abs())
        .fold(0.0, f64::max);
    (agree, pen)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some((data, n)) = common::data_and_count(64)? else {
        return Ok(());
    };
    let hand = load_hand(None)?;
    let mesh = geom::load_mesh(multidex_mesh_path(&data.join("multidex/objects"), APPLE))?;
    let npy = data.join("reference/gendexgrasp_apple_grasps/apple_final_q.npy");
    let mut gendex = sim::grasp_input::read_grasps(&npy, &hand)?.grasps;
    gendex.truncate(n);
    let sets = [
        ("GenDexGrasp", gendex),
        ("training", common::training_grasps(&hand, APPLE, n)?),
    ];
    for protocol in [Protocol::Isaac, Protocol::Strict] {
        let ev = Evaluator::new(protocol, sim::protocol::PUSH_STEPS, hand.clone())?;
        for (set, grasps) in &sets {
            let clock = Instant::now();
            let base = evaluate(&ev, &mesh, grasps, &Pose::IDENTITY)?;
            let ok = base.iter().filter(|r| r.success).count();
            println!(
                "{} {set}: canonical {ok}/{} ({:.1} s)",
                protocol.name(),
                base.len(),
                clock.elapsed().as_secs_f64()
            );
            for case in cases() {
                let edited: Vec<Vec<f64>> = grasps.iter().map(|g| (case.edit)(g)).collect();
                let other = evaluate(&ev, &mesh, &edited, &case.motion)?;
                let (agree, pen) = compare(&base, &other);
                println!(
                    "  {:<22} success {:>3}  agree {:>5.1}%  max |d pen| {pen:.2e} mm",
                    case.name,
                    other.iter().filter(|r| r.success).count(),
                    100.0 * agree as f64 / base.len() as f64
                );
            }
        }
    }
    Ok(())
}
