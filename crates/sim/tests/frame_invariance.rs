//! A verdict does not depend on the frame the scene is written in: moving the apple mesh and its
//! grasps together by a rotation of the cube group (the 24 rotations that map the six push
//! directions onto themselves) and a translation of up to 2 m leaves every verdict, every
//! displacement (carried to the direction it now acts along, up to rounding) and every penetration unchanged, on
//! real grasps (GenDexGrasp's and the project's own training grasps), in both variants. Rounding
//! the grasps to f32 leaves the verdicts unchanged too. On every engine of the build (Rapier, and
//! MuJoCo with the `mujoco` feature). Needs ../shared/data (skips without it).

use hand::pose::{mat_t_vec, Mat3};
use hand::{HandModel, Pose};
use rand::{Rng, SeedableRng};
use sim::grasp_input::read_grasps;
use sim::object::{DecompositionCache, ObjectModel};
use sim::protocol::{Protocol, DIRECTIONS};
use sim::{Engine, Evaluator, GraspReport};

const APPLE: &str = "contactdb+apple";
/// Grasps taken from each set.
const PER_SET: usize = 5;
/// Random group elements tried.
const MOTIONS: usize = 4;

/// Relative difference allowed between a displacement (or rotation) and its moved counterpart,
/// on top of 1 µm (1 mdeg): the moved scene starts from the same state up to the rounding of
/// the motion, which 60 steps of contact dynamics carry further. Rapier stays within 1 µm and
/// 1 mdeg; MuJoCo with torsional friction (`sim::mjcf::TORSIONAL_FRICTION`) reaches 0.3%
/// (1.3 µm on a 1.9 mm displacement, 0.04 degree on 14). Every verdict must be equal exactly.
const ROUNDING: f64 = 1e-2;

/// The 24 proper rotations among the signed permutation matrices.
fn cube_group() -> Vec<Mat3> {
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut out = Vec::new();
    for p in perms {
        for signs in 0..8 {
            let mut m = [[0.0; 3]; 3];
            for (row, &col) in p.iter().enumerate() {
                m[row][col] = if signs >> row & 1 == 1 { -1.0 } else { 1.0 };
            }
            let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
            if det > 0.0 {
                out.push(m);
            }
        }
    }
    out
}

fn real_grasps(data: &std::path::Path, hand: &HandModel) -> Vec<Vec<f64>> {
    let npy = data.join("reference/gendexgrasp_apple_grasps/apple_final_q.npy");
    let mut grasps = read_grasps(&npy, hand).unwrap().grasps;
    grasps.truncate(PER_SET);
    let synth =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/synth/grasps.json");
    let set = read_grasps(&synth, hand).unwrap();
    grasps.extend(
        set.grasps
            .into_iter()
            .zip(set.objects)
            .filter(|(_, o)| o.as_deref() == Some(APPLE))
            .map(|(g, _)| g)
            .take(PER_SET),
    );
    assert_eq!(grasps.len(), 2 * PER_SET);
    grasps
}

fn evaluate(ev: &Evaluator, mesh: &geom::Mesh, grasps: &[Vec<f64>], by: &Pose) -> Vec<GraspReport> {
    let validation = geom::MeshValidation {
        max_extent: f64::INFINITY,
        ..geom::MeshValidation::default()
    };
    let mesh = mesh.map_vertices(&validation, |v| by.apply(v)).unwrap();
    let object = ObjectModel::new(APPLE, mesh, &DecompositionCache::in_memory()).unwrap();
    let grasps: Vec<Vec<f64>> = grasps.iter().map(|g| by.carry_grasp(g)).collect();
    ev.evaluate(&object, &grasps, 0)
}

#[test]
fn verdicts_displacements_settle_motion_and_penetration_ignore_the_scene_frame() {
    let Some(data) = geom::shared_data_dir() else {
        eprintln!("skipped: ../shared/data not found");
        return;
    };
    let hand = HandModel::shadowhand().unwrap();
    let mesh = geom::load_mesh(sim::job::multidex_mesh_path(
        &data.join("multidex/objects"),
        APPLE,
    ))
    .unwrap();
    let grasps = real_grasps(&data, &hand);
    let group = cube_group();
    assert_eq!(group.len(), 24);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(22);
    let motions: Vec<Pose> = (0..MOTIONS)
        .map(|_| {
            let rotation = group[rng.random_range(1..group.len())];
            let direction = geom::vec3::normalize([
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ]);
            let reach = rng.random_range(0.0..2.0);
            Pose {
                rotation,
                translation: geom::vec3::scale(direction, reach),
            }
        })
        .collect();
    let engines = Engine::ALL.into_iter().filter(|e| e.is_available());
    for (engine, protocol) in engines.flat_map(|e| Protocol::ALL.map(|p| (e, p))) {
        let ev = Evaluator::new(protocol, 60, hand.clone())
            .unwrap()
            .on(engine)
            .unwrap();
        let base = evaluate(&ev, &mesh, &grasps, &Pose::IDENTITY);
        assert!(base.iter().all(|r| r.error.is_none()), "{base:?}");
        assert!(
            base.iter().any(|r| r.success),
            "{engine} {}: nothing holds",
            protocol.name()
        );
        for by in &motions {
            let other = evaluate(&ev, &mesh, &grasps, by);
            for (i, (a, b)) in base.iter().zip(&other).enumerate() {
                let label = format!("{engine} {} grasp {i} under {by:?}", protocol.name());
                assert_eq!(a.success, b.success, "{label}");
                assert_eq!(a.clean, b.clean, "{label}");
                assert_eq!(a.pushes_run, b.pushes_run, "{label}");
                assert!(
                    (a.penetration_mm - b.penetration_mm).abs() < 1e-6,
                    "{label}: {} vs {} mm",
                    a.penetration_mm,
                    b.penetration_mm
                );
                let (x, y) = (a.settle.unwrap(), b.settle.unwrap());
                assert!(
                    (x.displacement_m - y.displacement_m).abs()
                        < 1e-6 + ROUNDING * x.displacement_m
                        && (x.rotation_deg - y.rotation_deg).abs()
                            < 1e-3 + ROUNDING * x.rotation_deg,
                    "{label}: settle {y:?}, {x:?} unmoved"
                );
                // the push along moved direction k is the push along R^T d_k before the motion
                for (k, d) in DIRECTIONS.iter().enumerate() {
                    let back = mat_t_vec(&by.rotation, *d);
                    let j = DIRECTIONS
                        .iter()
                        .position(|e| geom::vec3::dot(*e, back) > 0.5)
                        .unwrap();
                    let (x, y) = (a.displacement_m[j], b.displacement_m[k]);
                    assert!(
                        (x.is_nan() && y.is_nan()) || (x - y).abs() < 1e-6 + ROUNDING * x.abs(),
                        "{label}: direction {k}: {y} m, {x} m unmoved"
                    );
                    let (x, y) = (a.rotation_deg[j], b.rotation_deg[k]);
                    assert!(
                        (x.is_nan() && y.is_nan()) || (x - y).abs() < 1e-3 + ROUNDING * x.abs(),
                        "{label}: direction {k}: {y} deg, {x} deg unmoved"
                    );
                }
            }
        }
        let single: Vec<Vec<f64>> = grasps
            .iter()
            .map(|g| g.iter().map(|&v| v as f32 as f64).collect())
            .collect();
        let rounded = evaluate(&ev, &mesh, &single, &Pose::IDENTITY);
        let agree = base
            .iter()
            .zip(&rounded)
            .filter(|(a, b)| a.success == b.success)
            .count();
        assert_eq!(
            agree,
            base.len(),
            "{engine} {}: f32 copies",
            protocol.name()
        );
    }
}
