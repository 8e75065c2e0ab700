//! The polish brings grasps sunk into an object back to its surface: grasps started 0-2 cm inside
//! the lemon (the initialiser with a negative gap, the way the model's samples sink in) end with
//! their deepest hand point at most 2.5 mm inside, most of them; the palm moves out by a few
//! centimetres (measured 0.8-5.9 cm, median 2.1 cm), less than the lemon's size. Ranking keeps
//! the polished grasps of lowest final energy.

use geom::{load_mesh, shared_data_dir};
use hand::GraspSet;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use synth::pipeline::load_synth_hand;
use synth::{
    polish, polish_all, polish_best, polish_set, EnergyWeights, InitConfig, Initializer,
    PolishConfig, PolishTarget, SynthHand,
};

/// Twelve grasps sunk 0-2 cm into the lemon and a 300-step polish.
struct Lemon {
    hand: SynthHand,
    config: PolishConfig,
    target: PolishTarget,
    sunk: GraspSet,
}

/// Runs `test` on the lemon fixture, or says it is skipped without the shared data.
fn with_lemon(test: impl FnOnce(&Lemon)) {
    match lemon() {
        Some(lemon) => test(&lemon),
        None => println!("skipped: no shared data"),
    }
}

fn lemon() -> Option<Lemon> {
    let data = shared_data_dir()?;
    let hand = load_synth_hand(None).unwrap();
    let mesh = load_mesh(data.join("multidex/objects/ycb/lemon/lemon.stl")).unwrap();
    let config = PolishConfig {
        steps: 300,
        ..PolishConfig::default()
    };
    let target = PolishTarget::new(&mesh, &config).unwrap();
    let init = Initializer::new(
        &hand,
        mesh.vertices(),
        InitConfig {
            gap_min: -0.02,
            gap_max: 0.0,
            ..InitConfig::default()
        },
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let starts: Vec<Vec<f64>> = (0..12).map(|_| init.sample(&mut rng).grasp).collect();
    let sunk = GraspSet::from_rows(hand.model.dof(), &starts).unwrap();
    Some(Lemon {
        hand,
        config,
        target,
        sunk,
    })
}

#[test]
fn polish_lifts_sunk_grasps_to_the_surface() {
    with_lemon(|lemon| {
        let (hand, config, target, sunk) = (&lemon.hand, &lemon.config, &lemon.target, &lemon.sunk);
        let energy = target.energy(hand, EnergyWeights::default());
        let polished = polish_set(hand, target, sunk, config, 0).unwrap();
        let depth = |g: &[f64]| energy.energy(g, &[0]).unwrap().max_penetration;
        let before: Vec<f64> = sunk.iter().map(depth).collect();
        let after: Vec<f64> = polished.iter().map(depth).collect();
        println!("deepest point before {before:.4?}\nafter {after:.4?}");
        assert!(
            before.iter().filter(|d| **d > 0.005).count() >= 8,
            "the starts should be sunk: {before:?}"
        );
        let lifted = after.iter().filter(|d| **d <= 0.0025).count();
        assert!(lifted >= 10, "{lifted} of 12 within 2.5 mm: {after:?}");
        let palm = |g: &[f64]| {
            let poses = hand.model.link_poses(g).unwrap();
            poses[hand.palm.link].apply(hand.palm.center)
        };
        let moved: Vec<f64> = sunk
            .iter()
            .zip(polished.iter())
            .map(|(a, b)| {
                let (pa, pb) = (palm(a), palm(b));
                (0..3).map(|k| (pa[k] - pb[k]).powi(2)).sum::<f64>().sqrt()
            })
            .collect();
        println!("palm moved {moved:.4?} m");
        let mut sorted = moved.clone();
        sorted.sort_by(f64::total_cmp);
        assert!(
            sorted[sorted.len() / 2] < 0.03 && sorted[sorted.len() - 1] < 0.08,
            "{moved:?}"
        );
        let again = polish_set(hand, target, sunk, config, 0).unwrap();
        assert_eq!(again.as_flat(), polished.as_flat(), "not deterministic");
    });
}

#[test]
fn the_best_polished_grasps_are_those_of_lowest_final_energy_in_their_order() {
    with_lemon(|lemon| {
        let (hand, config, target, sunk) = (&lemon.hand, &lemon.config, &lemon.target, &lemon.sunk);
        let seed = 7;
        let finals: Vec<f64> = polish_all(hand, target, sunk, config, seed)
            .unwrap()
            .iter()
            .map(|r| r.terms.total)
            .collect();
        let energy = target.energy(hand, EnergyWeights::default());
        let first = sunk.get(0).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(0);
        let alone = polish(&energy, first, config, &mut rng).unwrap();
        assert_eq!(
            alone.terms.total, finals[0],
            "grasp 0 polishes the same alone"
        );
        let mut lowest: Vec<usize> = (0..finals.len()).collect();
        lowest.sort_by(|&a, &b| finals[a].total_cmp(&finals[b]));
        lowest.truncate(5);
        lowest.sort_unstable();
        let all = polish_set(hand, target, sunk, config, seed).unwrap();
        let best = polish_best(hand, target, sunk, config, seed, 5).unwrap();
        assert_eq!(best.len(), 5);
        for (row, &i) in best.iter().zip(&lowest) {
            assert_eq!(Some(row), all.get(i), "kept grasp {i}");
        }
        let mean = |idx: &[usize]| idx.iter().map(|&i| finals[i]).sum::<f64>() / idx.len() as f64;
        let every: Vec<usize> = (0..finals.len()).collect();
        assert!(mean(&lowest) < mean(&every), "{finals:?}");
        let more = polish_best(hand, target, sunk, config, seed, 99).unwrap();
        assert_eq!(more.as_flat(), all.as_flat(), "keep >= n keeps every grasp");
        assert_eq!(
            PolishConfig {
                oversample: 3,
                ..*config
            }
            .draws(64),
            192
        );
    });
}
