//! The penetration term: it sees every hand point inside the object, it is off in the paper's loss,
//! and descending the refinement loss pulls the fingers out of the object (the paper's loss, on 64
//! grasps over 100 steps, pushes them in: see the refine_figures example).

mod common;

use diffphys::{refine, ContactPadding, PhysConfig, PhysLoss, RefineOptions, DEPTH_UNIT};

#[test]
fn l_pen_is_the_mean_squared_depth_of_every_surface_point() {
    let Some(data) = common::data("L_pen sum") else {
        return;
    };
    let field = common::object(&data, "apple", 32);
    let hand = common::hand(16);
    let paper = PhysLoss::new(&field, &hand, PhysConfig::default()).expect("loss");
    let refining = PhysLoss::new(&field, &hand, PhysConfig::refinement()).expect("loss");
    for g in common::apple_grasps(&data, 4) {
        let x = g.to_vec();
        // independently: every surface point, no candidate selection
        let points = hand
            .transform_points(&x, &hand.surface().points)
            .expect("fk");
        let (mut sum, mut deepest) = (0.0, 0.0f64);
        for p in points {
            if let Some(s) = field.sample(p) {
                let depth = (-s.distance).max(0.0);
                sum += (depth / DEPTH_UNIT).powi(2);
                deepest = deepest.max(depth);
            }
        }
        let expected = sum / hand.surface().points.len() as f64;
        assert!(expected > 0.0, "GenDexGrasp's apple grasps penetrate");
        let a = paper.evaluate_one(0, &x, false).expect("eval");
        let b = refining.evaluate_one(0, &x, false).expect("eval");
        assert!((a.penetration - expected).abs() <= 1e-12 * expected);
        assert_eq!(a.max_depth, deepest);
        assert_eq!(a.penetration, b.penetration);
        // off in the paper's loss, weighted by a3 in the refinement loss
        let a3 = PhysConfig::REFINEMENT_PENETRATION_WEIGHT;
        assert!((b.loss - a.loss - a3 * expected).abs() <= 1e-12 * b.loss);
    }
}

#[test]
fn refining_with_l_pen_pulls_the_hand_out_further_than_the_paper_loss() {
    let Some(data) = common::data("refine depth") else {
        return;
    };
    let field = common::object(&data, "apple", 32);
    let hand = common::hand(16);
    let grasps = common::apple_grasps(&data, 4);
    let options = RefineOptions {
        iters: 20,
        padding: ContactPadding::constant(2e-3),
        ..RefineOptions::default()
    };
    let depth = |config: PhysConfig| -> (f64, f64) {
        let loss = PhysLoss::new(&field, &hand, config).expect("loss");
        let out: Vec<_> = refine(&loss, &grasps, &options)
            .expect("options")
            .into_iter()
            .map(|r| r.expect("refined"))
            .collect();
        let n = out.len() as f64;
        (
            out.iter().map(|o| o.before.max_depth).sum::<f64>() / n,
            out.iter().map(|o| o.after.max_depth).sum::<f64>() / n,
        )
    };
    let (before, paper) = depth(PhysConfig::default());
    let (_, refined) = depth(PhysConfig::refinement());
    println!(
        "mean deepest point: {:.2} mm; after 20 steps {:.2} mm (paper's L_phys), {:.2} mm (with L_pen)",
        1e3 * before,
        1e3 * paper,
        1e3 * refined
    );
    assert!(
        refined < before - 1e-3,
        "L_pen must pull the hand out by 1 mm or more"
    );
    assert!(refined < paper);
}
