//! A PointNet++ single-scale-grouping encoder of the object cloud (Qi et al. 2017, "PointNet++",
//! section 3.2), as SceneDiffuser's scene model uses it (Huang et al. 2023).
//!
//! Each set-abstraction level keeps `M` centres by farthest point sampling, groups `k` neighbours
//! of each centre (ball query of radius `r`), runs a shared MLP on `[p_j - c_i, f_j]` and
//! max-pools over the group: `f'_i = max_j MLP([p_j - c_i, f_j])`. The last level's tokens, plus a
//! learned linear embedding of their centres (the pooled features carry only relative
//! coordinates), are the context of the denoiser's cross-attention.
//!
//! Ball query here: the `k` nearest points, each one farther than `r` replaced by the nearest (the
//! centre itself), i.e. the points of the ball padded with the centre as PointNet++ pads with its
//! first hit (PointNet++ takes the first `k` hits in index order; the nearest `k` are
//! order-independent). FPS is `geom::fps` with a fixed seed, so the encoder is a deterministic
//! function of the cloud (it is not rotation-equivariant: nothing in this model is).

use crate::error::{BaselineError, Result};
use crate::layers::Mlp;
use candle_core::{Device, Module, Tensor};
use candle_nn::{linear, Linear, VarBuilder};
use serde::{Deserialize, Serialize};

/// The fixed seed of the farthest point sampling's first point.
const FPS_SEED: u64 = 0;

/// One set-abstraction level.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetAbstractionConfig {
    /// Centres kept `M` (all points, in order, when `M` equals the input count).
    pub centres: usize,
    /// Neighbours grouped per centre, `k` (PointNet++'s `nsample`).
    pub neighbours: usize,
    /// Ball radius `r`, metres (converted to the network frame by the normaliser's length scale).
    pub radius: f64,
    /// Widths of the shared MLP.
    pub mlp: Vec<usize>,
}

/// The groups of one level: centre indices and, per centre, `k` neighbour indices (row-major
/// `[M, k]`), all into the level's input points.
#[derive(Clone, Debug, PartialEq)]
pub struct Grouping {
    /// `M` centre indices, in FPS order.
    pub centres: Vec<usize>,
    /// `[M, k]` neighbour indices, nearest first.
    pub neighbours: Vec<usize>,
}

/// FPS centres and ball-query groups of `points` (see the module doc).
pub fn group(points: &[[f32; 3]], centres: usize, k: usize, radius: f32) -> Result<Grouping> {
    let centre_idx = if centres == points.len() {
        (0..centres).collect()
    } else {
        geom::fps(points, centres, FPS_SEED)?
    };
    let index = geom::KnnIndex::new(points)?;
    let r2 = radius * radius;
    let mut neighbours = Vec::with_capacity(centre_idx.len() * k);
    for &c in &centre_idx {
        let hits = index.nearest(points[c], k)?;
        let nearest = hits.first().map_or(c, |h| h.0);
        neighbours.extend(
            hits.iter()
                .map(|&(i, d2)| if d2 <= r2 { i } else { nearest }),
        );
    }
    Ok(Grouping {
        centres: centre_idx,
        neighbours,
    })
}

/// One level's parameters.
#[derive(Clone, Debug)]
struct Level {
    cfg: SetAbstractionConfig,
    radius: f32,
    mlp: Mlp,
}

/// The encoded object: `tokens [1, M, C]` (features plus centre embedding) and the centres.
#[derive(Clone, Debug)]
pub struct ObjectContext {
    /// `[1, M, C]`.
    pub tokens: Tensor,
    /// The `M` centres (network frame).
    pub centres: Vec<[f32; 3]>,
}

/// The PointNet++ SSG encoder.
#[derive(Clone, Debug)]
pub struct PointNetEncoder {
    levels: Vec<Level>,
    centre_embedding: Linear,
    input_points: usize,
}

impl PointNetEncoder {
    /// Levels `levels` over clouds of `input_points` points in a frame where one metre is
    /// `1 / length_scale` (prefixes `levels.{i}.mlp`, `centre_embedding`).
    pub fn new(
        vb: VarBuilder,
        levels: &[SetAbstractionConfig],
        input_points: usize,
        length_scale: f64,
    ) -> Result<Self> {
        validate_levels(levels, input_points)?;
        let mut features = 0;
        let levels = levels
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let mlp = Mlp::new(vb.pp(format!("levels.{i}.mlp")), 3 + features, &l.mlp)?;
                features = mlp.output();
                Ok(Level {
                    cfg: l.clone(),
                    radius: (l.radius / length_scale) as f32,
                    mlp,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            centre_embedding: linear(3, features, vb.pp("centre_embedding"))?,
            levels,
            input_points,
        })
    }

    /// The token width `C`.
    pub fn output(&self) -> usize {
        self.levels.last().map_or(0, |l| l.mlp.output())
    }

    /// Encodes one cloud (normalised centroid frame, at least the configured number of points;
    /// only the first `input_points` are used).
    pub fn forward(&self, cloud: &[[f32; 3]], device: &Device) -> Result<ObjectContext> {
        if cloud.len() < self.input_points {
            return Err(BaselineError::shape(
                "object cloud",
                format!("at least {} points", self.input_points),
                cloud.len().to_string(),
            ));
        }
        let mut points = cloud[..self.input_points].to_vec();
        let mut features: Option<Tensor> = None;
        for level in &self.levels {
            let c = &level.cfg;
            let g = group(&points, c.centres, c.neighbours, level.radius)?;
            let mut rel = Vec::with_capacity(g.neighbours.len() * 3);
            for (row, &ci) in g.neighbours.chunks_exact(c.neighbours).zip(&g.centres) {
                let centre = points[ci];
                for &j in row {
                    rel.extend((0..3).map(|a| points[j][a] - centre[a]));
                }
            }
            let rows = g.neighbours.len();
            let rel = Tensor::from_vec(rel, (rows, 3), device)?;
            let input = match &features {
                None => rel,
                Some(f) => {
                    let idx: Vec<u32> = g.neighbours.iter().map(|&i| i as u32).collect();
                    let idx = Tensor::from_vec(idx, rows, device)?;
                    Tensor::cat(&[rel, f.index_select(&idx, 0)?], 1)?
                }
            };
            let h = level.mlp.forward(&input)?;
            features = Some(max_pool(&h, g.centres.len(), c.neighbours)?);
            points = g.centres.iter().map(|&i| points[i]).collect();
        }
        let features =
            features.ok_or_else(|| BaselineError::config("encoder", "no set-abstraction level"))?;
        let m = points.len();
        let pos = Tensor::from_vec(
            points.iter().flatten().copied().collect::<Vec<f32>>(),
            (m, 3),
            device,
        )?;
        let tokens = (features + self.centre_embedding.forward(&pos)?)?.unsqueeze(0)?;
        Ok(ObjectContext {
            tokens,
            centres: points,
        })
    }
}

/// `out[m, c] = max_j h[m k + j, c]` of `h [M k, C]`, as a gather of the maxima (the gradient
/// flows to the selected entries only: one scatter instead of candle's mask-based max backward).
pub fn max_pool(h: &Tensor, m: usize, k: usize) -> Result<Tensor> {
    let (rows, width) = h.dims2()?;
    if rows != m * k {
        return Err(BaselineError::shape(
            "grouped features",
            format!("{m} x {k} rows"),
            rows.to_string(),
        ));
    }
    let arg = h
        .detach()
        .reshape((m, k, width))?
        .argmax(1)?
        .flatten_all()?
        .to_vec1::<u32>()?;
    let flat: Vec<u32> = arg
        .iter()
        .enumerate()
        .map(|(i, &j)| {
            let (centre, channel) = (i / width, i % width);
            ((centre * k + j as usize) * width + channel) as u32
        })
        .collect();
    let idx = Tensor::from_vec(flat, m * width, h.device())?;
    Ok(h.flatten_all()?
        .index_select(&idx, 0)?
        .reshape((m, width))?)
}

/// Checks that each level keeps at most its input's points and groups no more than those.
pub fn validate_levels(levels: &[SetAbstractionConfig], input_points: usize) -> Result<()> {
    let bad = |m: String| Err(BaselineError::config("PointNet++ levels", m));
    if levels.is_empty() {
        return bad("at least one set-abstraction level is needed".into());
    }
    let mut prev = input_points;
    for (i, l) in levels.iter().enumerate() {
        if l.centres == 0 || l.centres > prev || l.neighbours == 0 || l.neighbours > prev {
            return bad(format!(
                "level {i}: {prev} points -> {} centres with {} neighbours is impossible",
                l.centres, l.neighbours
            ));
        }
        if !(l.radius > 0.0 && l.radius.is_finite()) {
            return bad(format!("level {i}: radius {} must be positive", l.radius));
        }
        if l.mlp.is_empty() || l.mlp.contains(&0) {
            return bad(format!(
                "level {i}: MLP widths {:?} must be positive",
                l.mlp
            ));
        }
        prev = l.centres;
    }
    Ok(())
}
