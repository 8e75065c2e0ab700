//! The evaluation grid: the resolution at which a grasp is tested (docs/protocol.md,
//! "Invariance and stability").
//!
//! The test is chaotic below a tenth of a millimetre: a contact that appears or vanishes in one
//! step of the settle can move the object by millimetres, so two inputs a rounding error apart
//! (the f32 and f64 copies of a grasp, or one grasp written in two frames) may part ways. Rounding
//! every grasp to a grid before the test makes the verdict a function of the grasp at the grid's
//! resolution: inputs that differ by less than their own rounding almost always share a grid point
//! and so run the same simulation. An f32 copy crosses a grid boundary with probability about
//! `2 * 2^-24 |x| / step` per coordinate, largest for joints near 1.5 rad (about 2e-4 each).
//!
//! The grid is finer than a robot can position a hand (0.1 mm, about 0.06 degree); neighbouring
//! grid points are still independent draws of a chaotic test.
//! Penetration and contacts are reported for the rounded grasp.

/// Grid of the root translation in the scene frame (m).
pub const TRANSLATION_STEP: f64 = 1e-4;
/// Grid of the two rotation columns in the scene frame (a rotation error below about 1e-3 rad).
pub const ROTATION_STEP: f64 = 1e-3;
/// Grid of the joint coordinates (rad, or m for a prismatic joint).
pub const JOINT_STEP: f64 = 1e-3;

/// `step * round(x / step)`.
fn round_to(x: f64, step: f64) -> f64 {
    (x / step).round() * step
}

/// Rounds a root `[t (3), r6 (6)]` in place.
pub fn root(root: &mut [f64]) {
    for (k, x) in root.iter_mut().enumerate() {
        *x = round_to(
            *x,
            if k < 3 {
                TRANSLATION_STEP
            } else {
                ROTATION_STEP
            },
        );
    }
}

/// Rounds joint coordinates in place.
pub fn joints(joints: &mut [f64]) {
    for x in joints {
        *x = round_to(*x, JOINT_STEP);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_a_rounding_apart_share_a_grid_point() {
        let g = [0.123_456_7, -0.05, 0.2, 0.7, 0.1, -0.7, 0.0, 1.0, 0.0];
        let mut a = g;
        let mut b = g.map(|x| x as f32 as f64);
        root(&mut a);
        root(&mut b);
        assert_eq!(a, b);
        assert!((a[0] - 0.1235).abs() < 1e-12);
        let mut q = [1.234_56, -0.349];
        joints(&mut q);
        assert!((q[0] - 1.235).abs() < 1e-12 && (q[1] + 0.349).abs() < 1e-12);
    }
}
