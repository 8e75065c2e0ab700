//! The contacts' force limits under the real hand's actuator torques.

use synth::pipeline::load_synth_hand;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A fingertip presses with a few newtons (its MCP joint, 0.9 N m, sits about 9 cm back), a
/// proximal phalanx with more (a shorter lever), the palm with the most (only the wrist above it):
/// the limits follow the lever arms of the joints above each point.
#[test]
fn force_limits_follow_the_lever_arms() {
    let hand = load_synth_hand(None).unwrap();
    let names: Vec<&str> = hand
        .model
        .tree()
        .links()
        .iter()
        .map(|l| l.name.as_str())
        .collect();
    let limits_on = |link: &str| -> Vec<f64> {
        hand.candidates
            .iter()
            .zip(&hand.candidate_force_limits)
            .filter(|(lp, _)| names[lp.link] == link)
            .map(|(_, &f)| f)
            .collect()
    };
    let palm = median(limits_on("palm"));
    for finger in ["ff", "mf", "rf", "lf", "th"] {
        let distal = median(limits_on(&format!("{finger}distal")));
        let proximal = median(limits_on(&format!("{finger}proximal")));
        println!("{finger}: distal {distal:.1} N, proximal {proximal:.1} N, palm {palm:.1} N");
        assert!((3.0..30.0).contains(&distal), "{finger} distal: {distal} N");
        assert!(
            proximal > distal,
            "{finger}: proximal {proximal} <= distal {distal}"
        );
        assert!(palm > distal, "{finger}: palm {palm} <= distal {distal}");
    }
    assert!(hand
        .candidate_driven
        .iter()
        .zip(&hand.candidates)
        .all(|(&d, lp)| d == (names[lp.link] != "palm")));
}
