//! The surface measurement's cutoff: skipping points far from the object's bounding box changes none
//! of the figures drawn from it.

mod common;

use hand::HandModel;
use sim::contact::{SurfaceContact, CONTACT_DISTANCE};

#[test]
fn the_cutoff_keeps_penetration_contacts_and_every_near_distance() {
    let hand = HandModel::shadowhand().unwrap();
    // a box 3 mm wider than the pinch on each side: the tips sit inside it
    let (grasp, object) = common::pinch(&hand, -0.003);
    let grasp = object.frame().grasp(&grasp, hand.decoding());
    let cut = SurfaceContact::measure(&hand, &object, &grasp, CONTACT_DISTANCE).unwrap();
    let all = SurfaceContact::measure(&hand, &object, &grasp, f64::INFINITY).unwrap();
    assert!(all.distances.iter().all(|d| d.is_finite()));
    assert!(all.penetration_mm() > 2.0, "{}", all.penetration_mm());
    assert_eq!(cut.penetration_mm(), all.penetration_mm());
    assert_eq!(
        cut.links_within(CONTACT_DISTANCE),
        all.links_within(CONTACT_DISTANCE)
    );
    let skipped = cut.distances.iter().filter(|d| d.is_infinite()).count();
    assert!(
        skipped > all.distances.len() / 2,
        "only {skipped} points skipped"
    );
    for (c, a) in cut.distances.iter().zip(&all.distances) {
        if c.is_finite() {
            assert_eq!(c, a);
        } else {
            assert!(*a > CONTACT_DISTANCE, "skipped a point at {a} m");
        }
    }
}
