//! Down-sampling of point tokens (the paper's "Down-Sampling Layers"): farthest point sampling
//! (FPS) in xyz picks `M` of the `N` points, each sampled point gathers its `k` nearest input
//! points, and each channel is max-pooled over that neighbourhood:
//!
//! * multivector channel `c`: the neighbour's multivector whose scalar component `x_c[0]` is the
//!   largest (the scalar is invariant, so the choice is too and the pooled multivector transforms
//!   with the data: E(3)-equivariant);
//! * scalar channel `t`: the plain maximum.
//!
//! Gradients flow to the selected entries (an `index_select`). The sampled positions are returned
//! too. FPS starts from the point farthest from the centroid ([`FpsStart::FarthestFromCentroid`]:
//! permutation-invariant and E(3)-equivariant) or from a seeded random point
//! ([`FpsStart::Seeded`], `geom::fps`: deterministic by seed but tied to the input order).
//! Neighbours come from `geom::knn`.

use candle_core::{DType, Device, Result, Tensor};

/// How farthest point sampling picks its first point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FpsStart {
    /// The point farthest from the centroid (lowest index on exact ties).
    FarthestFromCentroid,
    /// A uniformly drawn point (ChaCha8 from the seed), as `geom::fps`.
    Seeded(u64),
}

/// Parameters of a down-sampling layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DownsampleConfig {
    /// Points kept, `M`.
    pub samples: usize,
    /// Neighbours pooled per kept point, `k` (including the point itself).
    pub neighbours: usize,
    /// The first FPS point.
    pub start: FpsStart,
}

/// The pooled tokens.
#[derive(Clone, Debug)]
pub struct Downsampled {
    /// `[B, M, C, 16]`.
    pub mv: Tensor,
    /// `[B, M, S]`.
    pub s: Tensor,
    /// `[B, M, 3]`, the sampled positions (no gradient).
    pub positions: Tensor,
    /// Per batch element, the sampled point indices in FPS order.
    pub indices: Vec<Vec<usize>>,
}

const LAYER: &str = "downsample";

/// FPS from the point farthest from the centroid, in f64.
fn fps_from_centroid(points: &[[f64; 3]], k: usize) -> Vec<usize> {
    let n = points.len() as f64;
    let c = points.iter().fold([0.0; 3], |a, p| {
        [a[0] + p[0] / n, a[1] + p[1] / n, a[2] + p[2] / n]
    });
    let d2 =
        |a: &[f64; 3], b: &[f64; 3]| (0..3).map(|i| (a[i] - b[i]) * (a[i] - b[i])).sum::<f64>();
    let argmax = |v: &[f64]| {
        v.iter()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |b, (i, &x)| if x > b.1 { (i, x) } else { b },
            )
            .0
    };
    let mut current = argmax(&points.iter().map(|p| d2(p, &c)).collect::<Vec<_>>());
    let mut min_d2 = vec![f64::INFINITY; points.len()];
    let mut chosen = Vec::with_capacity(k);
    for _ in 0..k {
        chosen.push(current);
        for (m, p) in min_d2.iter_mut().zip(points) {
            *m = m.min(d2(p, &points[current]));
        }
        current = argmax(&min_d2);
    }
    chosen
}

fn geom_err(e: impl std::fmt::Display) -> candle_core::Error {
    candle_core::Error::Msg(format!("{LAYER}: {e}"))
}

/// Down-samples `(positions [B, N, 3], mv [B, N, C, 16], s [B, N, S])` to `M = cfg.samples`
/// tokens per batch element.
pub fn downsample(
    positions: &Tensor,
    mv: &Tensor,
    s: &Tensor,
    cfg: DownsampleConfig,
) -> Result<Downsampled> {
    let (&[b, n, three], &[bm, nm, c, sixteen], &[bs, ns, sc]) =
        (positions.dims(), mv.dims(), s.dims())
    else {
        candle_core::bail!(
            "{LAYER}: expected positions [B, N, 3], mv [B, N, C, 16], s [B, N, S], got {:?}, {:?}, {:?}",
            positions.dims(),
            mv.dims(),
            s.dims()
        );
    };
    if three != 3 || sixteen != 16 || (bm, nm) != (b, n) || (bs, ns) != (b, n) {
        candle_core::bail!(
            "{LAYER}: shapes disagree: positions {:?}, mv {:?}, s {:?}",
            positions.dims(),
            mv.dims(),
            s.dims()
        );
    }
    if cfg.samples == 0 || cfg.samples > n || cfg.neighbours == 0 || cfg.neighbours > n {
        candle_core::bail!(
            "{LAYER}: need 0 < samples ({}) <= N ({n}) and 0 < neighbours ({}) <= N",
            cfg.samples,
            cfg.neighbours
        );
    }
    let (m, k) = (cfg.samples, cfg.neighbours);
    let pos = positions
        .to_dtype(DType::F64)?
        .flatten_all()?
        .to_vec1::<f64>()?;
    let mv0 = mv
        .narrow(3, 0, 1)?
        .to_dtype(DType::F64)?
        .flatten_all()?
        .to_vec1::<f64>()?;
    let sv = s.to_dtype(DType::F64)?.flatten_all()?.to_vec1::<f64>()?;
    let (mut mv_rows, mut s_rows, mut indices) = (
        Vec::with_capacity(b * m * c),
        Vec::with_capacity(b * m * sc),
        Vec::with_capacity(b),
    );
    for bi in 0..b {
        let pts: Vec<[f64; 3]> = (0..n)
            .map(|i| core::array::from_fn(|a| pos[(bi * n + i) * 3 + a]))
            .collect();
        let pts32: Vec<[f32; 3]> = pts.iter().map(|p| p.map(|v| v as f32)).collect();
        let chosen = match cfg.start {
            FpsStart::FarthestFromCentroid => fps_from_centroid(&pts, m),
            FpsStart::Seeded(seed) => geom::fps(&pts32, m, seed).map_err(geom_err)?,
        };
        let queries: Vec<[f32; 3]> = chosen.iter().map(|&i| pts32[i]).collect();
        let nbrs = geom::knn(&pts32, &queries, k).map_err(geom_err)?;
        for hood in nbrs.chunks_exact(k) {
            let best = |value: &dyn Fn(usize) -> f64| {
                hood.iter()
                    .copied()
                    .fold((hood[0], f64::NEG_INFINITY), |acc, j| {
                        if value(j) > acc.1 {
                            (j, value(j))
                        } else {
                            acc
                        }
                    })
                    .0
            };
            for ch in 0..c {
                let j = best(&|j| mv0[(bi * n + j) * c + ch]);
                mv_rows.push(((bi * n + j) * c + ch) as u32);
            }
            for t in 0..sc {
                let j = best(&|j| sv[(bi * n + j) * sc + t]);
                s_rows.push(((bi * n + j) * sc + t) as u32);
            }
        }
        indices.push(chosen);
    }
    let dev = mv.device();
    let gather = |rows: Vec<u32>, src: Tensor| -> Result<Tensor> {
        let len = rows.len();
        src.index_select(&Tensor::from_vec(rows, len, dev)?, 0)
    };
    let mv_out = gather(mv_rows, mv.reshape((b * n * c, 16))?)?.reshape((b, m, c, 16))?;
    let s_out = gather(s_rows, s.flatten_all()?)?.reshape((b, m, sc))?;
    let prow: Vec<u32> = indices
        .iter()
        .enumerate()
        .flat_map(|(bi, ch)| ch.iter().map(move |&i| (bi * n + i) as u32))
        .collect();
    let positions = gather(prow, positions.reshape((b * n, 3))?)?.reshape((b, m, 3))?;
    Ok(Downsampled {
        mv: mv_out,
        s: s_out,
        positions,
        indices,
    })
}

/// Positions `[B, N, 3]` from Rust arrays (a convenience for callers and tests).
pub fn positions_tensor(points: &[Vec<[f64; 3]>], dtype: DType, device: &Device) -> Result<Tensor> {
    let n = points.first().map_or(0, Vec::len);
    if points.iter().any(|p| p.len() != n) {
        candle_core::bail!("{LAYER}: every batch element needs the same point count");
    }
    let flat: Vec<f64> = points.iter().flatten().flatten().copied().collect();
    Tensor::from_vec(flat, (points.len(), n, 3), device)?.to_dtype(dtype)
}
