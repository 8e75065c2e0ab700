//! Conversions between the project's f64 geometry (`[f64; 3]`, `hand::Pose`) and Rapier's f32 glam types.

use geom::vec3::Vec3;
use rapier3d::math::{Mat3, Pose, Rotation, Vector};

/// `[f64; 3]` to Rapier's vector.
pub fn vector(v: Vec3) -> Vector {
    Vector::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

/// A row-major rotation matrix to a unit quaternion.
pub fn rotation(m: &[[f64; 3]; 3]) -> Rotation {
    let col = |j: usize| Vector::new(m[0][j] as f32, m[1][j] as f32, m[2][j] as f32);
    Rotation::from_mat3(&Mat3::from_cols(col(0), col(1), col(2))).normalize()
}

/// A hand pose to a Rapier pose.
pub fn pose(p: &hand::Pose) -> Pose {
    Pose::from_parts(vector(p.translation), rotation(&p.rotation))
}

/// The rotation angle (degrees) of `b a^-1`, the rotation that takes orientation `a` to `b`.
pub fn rotation_angle_deg(a: Rotation, b: Rotation) -> f64 {
    let w = (b * a.inverse()).w.abs().min(1.0) as f64;
    (2.0 * w.acos()).to_degrees()
}
