//! The normalised centroid frame shared with GAGrasp (`model::normalise`): clouds in, and the
//! rotations of the FFHNet-like augmentation.
//!
//! A cloud point maps to `(p - c) / s` and a grasp to `x = [(t - c) / s, r6, q_n]`. A rotation `R`
//! of the object about its centroid acts on `x` as `t -> R t`, `a -> R a`, `b -> R b` (the two
//! rotation columns), `q_n -> q_n`, and on the cloud as `p -> R p`.

use model::normalise::centroid;
use model::GraspNormaliser;
use rand::Rng;

/// A row-major 3x3 matrix.
pub type Mat3 = [[f64; 3]; 3];

/// A cloud (object frame, metres) in the network frame: its centroid `c` and `(p - c) / s`.
pub fn normalise_cloud(norm: &GraspNormaliser, cloud: &[[f64; 3]]) -> ([f64; 3], Vec<[f32; 3]>) {
    let c = centroid(cloud);
    (
        c,
        cloud.iter().map(|&p| norm.normalise_point(p, c)).collect(),
    )
}

/// `R v`.
pub fn rotate(r: &Mat3, v: [f64; 3]) -> [f64; 3] {
    core::array::from_fn(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

/// `R p` for each point of a normalised cloud.
pub fn rotate_cloud(r: &Mat3, cloud: &[[f32; 3]]) -> Vec<[f32; 3]> {
    cloud
        .iter()
        .map(|p| rotate(r, p.map(f64::from)).map(|v| v as f32))
        .collect()
}

/// A normalised grasp `x` rotated by `R` about the centroid: `t`, `a`, `b` rotate, joints stay.
pub fn rotate_grasp(r: &Mat3, x: &[f32]) -> Vec<f32> {
    let mut out = x.to_vec();
    for block in 0..3 {
        let v: [f64; 3] = core::array::from_fn(|i| f64::from(x[3 * block + i]));
        for (o, w) in out[3 * block..3 * block + 3].iter_mut().zip(rotate(r, v)) {
            *o = w as f32;
        }
    }
    out
}

/// A rotation uniform on SO(3) (Haar measure): the matrix of a normalised 4-D Gaussian quaternion.
pub fn random_rotation(rng: &mut impl Rng) -> Mat3 {
    loop {
        let q: [f64; 4] = core::array::from_fn(|_| rng.sample(rand_distr::StandardNormal));
        let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        if n > 1e-9 {
            return pga::embed::quaternion_to_matrix(q.map(|v| v / n));
        }
    }
}
