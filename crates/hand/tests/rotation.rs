//! 6D rotation encoding and decoding.

use hand::{matrix_to_rot6d, pose::rpy_matrix, rot6d_to_matrix, Rot6dDecoding};

fn orthonormal(r: &hand::pose::Mat3) -> bool {
    let rt = hand::pose::transpose(r);
    let p = hand::pose::mat_mul(&rt, r);
    let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
        - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    (0..3).all(|i| (0..3).all(|j| (p[i][j] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12))
        && (det - 1.0).abs() < 1e-12
}

#[test]
fn encode_decode_round_trip_and_orthonormality() {
    for (i, rpy) in [[0.1, 0.2, 0.3], [-2.0, 1.0, 0.5], [3.0, -1.4, -2.2]]
        .iter()
        .enumerate()
    {
        let r = rpy_matrix(*rpy);
        let r6 = matrix_to_rot6d(&r);
        for decoding in [Rot6dDecoding::Symmetric, Rot6dDecoding::GramSchmidt] {
            let back = rot6d_to_matrix(&r6, decoding);
            for a in 0..3 {
                for c in 0..3 {
                    assert!(
                        (back[a][c] - r[a][c]).abs() < 1e-12,
                        "case {i} {decoding:?}"
                    );
                }
            }
        }
    }
    // the printed MultiDex sample: unnormalised, non-orthogonal columns decode to a rotation,
    // and the two decodings differ (by about 6.6 degrees per MULTIDEX_FORMAT.md)
    let r6 = [-0.52, 1.735, 0.78475, -1.4634, 1.103, -1.8923];
    let s = rot6d_to_matrix(&r6, Rot6dDecoding::Symmetric);
    let g = rot6d_to_matrix(&r6, Rot6dDecoding::GramSchmidt);
    assert!(orthonormal(&s) && orthonormal(&g));
    let rel = hand::pose::mat_mul(&hand::pose::transpose(&s), &g);
    let angle = (((rel[0][0] + rel[1][1] + rel[2][2]) - 1.0) / 2.0)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees();
    assert!((angle - 6.6).abs() < 0.1, "{angle}");
}
