//! `SceneDiffuserLike`: a non-equivariant conditional DDPM over the 33-D grasp in GAGrasp's
//! normalised centroid frame (same schedule, T = 100, epsilon prediction, same normaliser), after
//! SceneDiffuser's grasp model (Huang et al. 2023):
//!
//! * object: a PointNet++ SSG encoder ([`crate::pointnet`]) whose last-level tokens are the
//!   cross-attention context;
//! * grasp: one token, `h = W_in x_t`; time `e = MLP(sinusoid(t))`;
//! * `blocks` x [ResBlock(h, e) + SpatialTransformer(h, context)], where
//!   ResBlock: `h + W_2 SiLU(GN(W_1 SiLU(GN(h)) + W_e SiLU(e)))` and
//!   SpatialTransformer: `u = W_pi GN(h)`; `u += SelfAttn(LN(u))`; `u += CrossAttn(LN(u), ctx)`;
//!   `u += GEGLU(LN(u))`; `h + W_po u`;
//! * out: `eps = W_out SiLU(GN(h))`.
//!
//! SceneDiffuser's 1x1 convolutions on its length-1 token sequence are the linear maps here. It
//! generates 27-D `[t, q]` in a rotation-canonicalised frame; this model generates the project's
//! 33-D `[t, r6, q]` so that it solves the same problem as GAGrasp, and is trained with GAGrasp's
//! L2 epsilon loss (SceneDiffuser: L1) on canonical object poses only, without augmentation.

use crate::error::{BaselineError, Result};
use crate::frame::normalise_cloud;
use crate::generator::{check_cloud, GraspGenerator, IterativeGenerator};
use crate::layers::{timestep_embedding, zero_linear, Attention, GegluFeedForward, Norm};
use crate::pointnet::{ObjectContext, PointNetEncoder, SetAbstractionConfig};
use candle_core::{DType, Device, Module, Tensor, Var};
use candle_nn::{linear, Linear, VarBuilder};
use hand::GraspSet;
use model::normalise::grasp_len;
use model::{DiffusionConfig, GraspNormaliser, Guidance, SamplerOptions};
use serde::{Deserialize, Serialize};

/// Widths and depths of the SceneDiffuser-like model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneDiffuserConfig {
    /// Hand joints (24).
    pub joints: usize,
    /// Object cloud points.
    pub cloud_points: usize,
    /// PointNet++ set-abstraction levels.
    pub levels: Vec<SetAbstractionConfig>,
    /// Width of the grasp token `d`.
    pub d_model: usize,
    /// ResBlock + SpatialTransformer pairs.
    pub blocks: usize,
    /// Attention heads.
    pub heads: usize,
    /// Width of one head.
    pub head_dim: usize,
    /// Width of the time embedding (the sinusoid has `d_model` features).
    pub time_dim: usize,
    /// GEGLU inner width = `ff_mult * heads * head_dim`.
    pub ff_mult: usize,
    /// Groups of the group norms (32).
    pub groups: usize,
    /// The diffusion process (GAGrasp's default: T = 100, linear betas 1e-4 to 1e-2).
    pub diffusion: DiffusionConfig,
}

impl SceneDiffuserConfig {
    /// SceneDiffuser's sizes (Huang et al. 2023): PointNet++ 2048/512/128/16 centres, radii
    /// 0.02/0.04/0.06/0.08 m, 32/32/16/16 neighbours, MLPs [32,32,64] [64,64,128]
    /// [128,128,256] [256,256,512]; d_model 512, 4 blocks, 8 heads x 64, time 1024, GEGLU x2,
    /// GroupNorm(32). About 23.0 M parameters.
    pub fn scene_diffuser() -> Self {
        let level = |centres, neighbours, radius, mlp: [usize; 3]| SetAbstractionConfig {
            centres,
            neighbours,
            radius,
            mlp: mlp.to_vec(),
        };
        Self {
            joints: 24,
            cloud_points: 2048,
            levels: vec![
                level(2048, 32, 0.02, [32, 32, 64]),
                level(512, 32, 0.04, [64, 64, 128]),
                level(128, 16, 0.06, [128, 128, 256]),
                level(16, 16, 0.08, [256, 256, 512]),
            ],
            d_model: 512,
            blocks: 4,
            heads: 8,
            head_dim: 64,
            time_dim: 1024,
            ff_mult: 2,
            groups: 32,
            diffusion: DiffusionConfig::default(),
        }
    }

    /// The same architecture at about GAGrasp's default parameter count (3.31 M): the encoder
    /// unchanged, d_model 192, 3 blocks, 3 heads x 64, time 384 (3.18 M; with 4 blocks it
    /// would be 4.05 M, at d_model 160 3.03 M).
    pub fn matched() -> Self {
        Self {
            d_model: 192,
            blocks: 3,
            heads: 3,
            head_dim: 64,
            time_dim: 384,
            ..Self::scene_diffuser()
        }
    }

    /// The same architecture at about the shipped GAGrasp's parameter count (the small size with
    /// keypoint tokens and surface features, 0.87 M): the encoder unchanged, d_model 96, 2
    /// blocks, 2 heads x 48, time 96 (0.89 M; with 3 blocks at d_model 64 it would be 0.80 M).
    pub fn small() -> Self {
        Self {
            d_model: 96,
            blocks: 2,
            heads: 2,
            head_dim: 48,
            time_dim: 96,
            ..Self::scene_diffuser()
        }
    }

    /// A tiny model for tests on clouds of `cloud_points` points (2 levels).
    pub fn tiny(cloud_points: usize) -> Self {
        Self {
            cloud_points,
            levels: vec![
                SetAbstractionConfig {
                    centres: cloud_points / 4,
                    neighbours: 8,
                    radius: 0.05,
                    mlp: vec![16, 16],
                },
                SetAbstractionConfig {
                    centres: cloud_points / 16,
                    neighbours: 4,
                    radius: 0.1,
                    mlp: vec![32],
                },
            ],
            d_model: 64,
            blocks: 2,
            heads: 2,
            head_dim: 32,
            time_dim: 128,
            groups: 4,
            ..Self::scene_diffuser()
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        crate::pointnet::validate_levels(&self.levels, self.cloud_points)?;
        let bad = |m: String| Err(BaselineError::config("scenediffuser config", m));
        let widths = [
            self.d_model,
            self.blocks,
            self.heads,
            self.head_dim,
            self.time_dim,
            self.ff_mult,
            self.groups,
        ];
        if widths.contains(&0) {
            return bad(format!("widths must be positive: {widths:?}"));
        }
        if !self.d_model.is_multiple_of(self.groups)
            || !(self.heads * self.head_dim).is_multiple_of(self.groups)
            || !self.d_model.is_multiple_of(2)
        {
            return bad(format!(
                "d_model {} (even) and heads x head_dim {} must be multiples of groups {}",
                self.d_model,
                self.heads * self.head_dim,
                self.groups
            ));
        }
        if self.diffusion.steps == 0 {
            return bad("the diffusion needs at least one step".into());
        }
        Ok(())
    }
}

/// ResBlock with the time embedding.
#[derive(Clone, Debug)]
struct ResBlock {
    norm1: Norm,
    lin1: Linear,
    emb: Linear,
    norm2: Norm,
    lin2: Linear,
}

impl ResBlock {
    fn new(vb: VarBuilder, cfg: &SceneDiffuserConfig) -> Result<Self> {
        let d = cfg.d_model;
        Ok(Self {
            norm1: Norm::new(vb.pp("norm1"), d, cfg.groups)?,
            lin1: linear(d, d, vb.pp("lin1"))?,
            emb: linear(cfg.time_dim, d, vb.pp("emb"))?,
            norm2: Norm::new(vb.pp("norm2"), d, cfg.groups)?,
            lin2: zero_linear(d, d, vb.pp("lin2"))?,
        })
    }

    /// `h [B, d]`, `e [B, time_dim]`.
    fn forward(&self, h: &Tensor, e: &Tensor) -> Result<Tensor> {
        let u = self.lin1.forward(&self.norm1.forward(h)?.silu()?)?;
        let u = (u + self.emb.forward(&e.silu()?)?)?;
        let u = self.lin2.forward(&self.norm2.forward(&u)?.silu()?)?;
        Ok((h + u)?)
    }
}

/// SpatialTransformer of depth 1 on the grasp token.
#[derive(Clone, Debug)]
struct SpatialTransformer {
    norm: Norm,
    proj_in: Linear,
    ln1: Norm,
    self_attn: Attention,
    ln2: Norm,
    cross_attn: Attention,
    ln3: Norm,
    ff: GegluFeedForward,
    proj_out: Linear,
}

impl SpatialTransformer {
    fn new(vb: VarBuilder, cfg: &SceneDiffuserConfig, context_dim: usize) -> Result<Self> {
        let inner = cfg.heads * cfg.head_dim;
        let (h, dh) = (cfg.heads, cfg.head_dim);
        Ok(Self {
            norm: Norm::new(vb.pp("norm"), cfg.d_model, cfg.groups)?,
            proj_in: linear(cfg.d_model, inner, vb.pp("proj_in"))?,
            ln1: Norm::new(vb.pp("ln1"), inner, 1)?,
            self_attn: Attention::new(vb.pp("self_attn"), inner, inner, h, dh)?,
            ln2: Norm::new(vb.pp("ln2"), inner, 1)?,
            cross_attn: Attention::new(vb.pp("cross_attn"), inner, context_dim, h, dh)?,
            ln3: Norm::new(vb.pp("ln3"), inner, 1)?,
            ff: GegluFeedForward::new(vb.pp("ff"), inner, cfg.ff_mult)?,
            proj_out: zero_linear(inner, cfg.d_model, vb.pp("proj_out"))?,
        })
    }

    /// `h [B, d]`, `context [1, M, C]`.
    fn forward(&self, h: &Tensor, context: &Tensor) -> Result<Tensor> {
        let u = self.proj_in.forward(&self.norm.forward(h)?)?.unsqueeze(1)?;
        let n = self.ln1.forward(&u)?;
        let u = (&u + self.self_attn.forward(&n, &n)?)?;
        let u = (&u + self.cross_attn.forward(&self.ln2.forward(&u)?, context)?)?;
        let u = (&u + self.ff.forward(&self.ln3.forward(&u)?)?)?;
        Ok((h + self.proj_out.forward(&u.squeeze(1)?)?)?)
    }
}

/// The SceneDiffuser-like epsilon network.
#[derive(Clone, Debug)]
pub struct SceneDiffuserNet {
    cfg: SceneDiffuserConfig,
    encoder: PointNetEncoder,
    input: Linear,
    time1: Linear,
    time2: Linear,
    blocks: Vec<(ResBlock, SpatialTransformer)>,
    out_norm: Norm,
    output: Linear,
}

impl SceneDiffuserNet {
    /// Builds the network under `vb` (prefixes `encoder`, `input`, `time.{0,1}`,
    /// `blocks.{i}.{res,transformer}`, `out_norm`, `output`).
    pub fn new(vb: VarBuilder, cfg: &SceneDiffuserConfig, norm: &GraspNormaliser) -> Result<Self> {
        cfg.validate()?;
        if norm.joints() != cfg.joints {
            return Err(BaselineError::config(
                "scenediffuser",
                format!(
                    "the normaliser has {} joints, the config {}",
                    norm.joints(),
                    cfg.joints
                ),
            ));
        }
        let d = grasp_len(cfg.joints);
        let encoder = PointNetEncoder::new(
            vb.pp("encoder"),
            &cfg.levels,
            cfg.cloud_points,
            norm.length_scale,
        )?;
        let blocks = (0..cfg.blocks)
            .map(|i| {
                let b = vb.pp(format!("blocks.{i}"));
                Ok((
                    ResBlock::new(b.pp("res"), cfg)?,
                    SpatialTransformer::new(b.pp("transformer"), cfg, encoder.output())?,
                ))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            input: linear(d, cfg.d_model, vb.pp("input"))?,
            time1: linear(cfg.d_model, cfg.time_dim, vb.pp("time.0"))?,
            time2: linear(cfg.time_dim, cfg.time_dim, vb.pp("time.1"))?,
            out_norm: Norm::new(vb.pp("out_norm"), cfg.d_model, cfg.groups)?,
            output: linear(cfg.d_model, d, vb.pp("output"))?,
            cfg: cfg.clone(),
            encoder,
            blocks,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SceneDiffuserConfig {
        &self.cfg
    }

    /// Encodes one cloud (normalised centroid frame).
    pub fn encode(&self, cloud: &[[f32; 3]]) -> Result<ObjectContext> {
        self.encoder.forward(cloud, &Device::Cpu)
    }

    /// `eps_theta [B, d]` of the flat normalised grasps `x [B * d]` at steps `t [B]`, all of the
    /// object `object`.
    pub fn predict_noise(&self, object: &ObjectContext, x: &[f32], t: &[usize]) -> Result<Tensor> {
        let d = grasp_len(self.cfg.joints);
        let b = t.len();
        if x.len() != b * d {
            return Err(BaselineError::shape(
                "noisy grasps",
                format!("{b} x {d} floats"),
                x.len().to_string(),
            ));
        }
        let dev = Device::Cpu;
        let x = Tensor::from_vec(x.to_vec(), (b, d), &dev)?;
        let e = timestep_embedding(t, self.cfg.d_model, &dev)?;
        let e = self.time2.forward(&self.time1.forward(&e)?.silu()?)?;
        let mut h = self.input.forward(&x)?;
        for (res, transformer) in &self.blocks {
            h = res.forward(&h, &e)?;
            h = transformer.forward(&h, &object.tokens)?;
        }
        Ok(self.output.forward(&self.out_norm.forward(&h)?.silu()?)?)
    }
}

/// The SceneDiffuser-like generator: network, normaliser, parameters.
#[derive(Clone, Debug)]
pub struct SceneDiffuserLike {
    name: String,
    net: SceneDiffuserNet,
    normaliser: GraspNormaliser,
    params: Vec<(String, Var)>,
}

impl SceneDiffuserLike {
    /// A freshly initialised model (parameters drawn from `seed`).
    pub fn new(
        name: &str,
        cfg: &SceneDiffuserConfig,
        normaliser: &GraspNormaliser,
        seed: u64,
    ) -> Result<Self> {
        let store = gatr::ParamStore::new(seed);
        let net =
            SceneDiffuserNet::new(store.var_builder(DType::F32, &Device::Cpu), cfg, normaliser)?;
        Ok(Self {
            name: name.to_string(),
            net,
            normaliser: normaliser.clone(),
            params: model::checkpoint::sorted_params(store.var_map())?,
        })
    }

    /// The network.
    pub fn net(&self) -> &SceneDiffuserNet {
        &self.net
    }

    /// The normaliser.
    pub fn normaliser(&self) -> &GraspNormaliser {
        &self.normaliser
    }

    /// The parameters, sorted by name.
    pub fn params(&self) -> &[(String, Var)] {
        &self.params
    }

    /// Sum over the batch of `|eps_theta(sqrt(ab_t) x_0 + sqrt(1 - ab_t) eps, O, t) - eps|^2`
    /// (paper eq. 6) for grasps `x0` of one object (normalised cloud `cloud`), with the steps
    /// `t` and noises `eps` given; returns the sum and the number of terms.
    pub fn noise_loss(
        &self,
        cloud: &[[f32; 3]],
        x0: &[&[f32]],
        t: &[usize],
        eps: &[f32],
    ) -> Result<(Tensor, usize)> {
        let ddpm = self.net.cfg.diffusion.ddpm()?;
        let d = grasp_len(self.net.cfg.joints);
        let mut xt = Vec::with_capacity(x0.len() * d);
        for ((g, &ti), e) in x0.iter().zip(t).zip(eps.chunks_exact(d)) {
            xt.extend(ddpm.q_sample(g, ti, e));
        }
        let object = self.net.encode(cloud)?;
        let pred = self.net.predict_noise(&object, &xt, t)?;
        let target = Tensor::from_vec(eps.to_vec(), (t.len(), d), &Device::Cpu)?;
        Ok(((pred - target)?.sqr()?.sum_all()?, t.len() * d))
    }
}

impl GraspGenerator for SceneDiffuserLike {
    fn name(&self) -> &str {
        &self.name
    }

    fn parameter_count(&self) -> usize {
        self.params.iter().map(|(_, p)| p.elem_count()).sum()
    }

    fn cloud_points(&self) -> usize {
        self.net.cfg.cloud_points
    }

    fn sample(&self, cloud: &[[f64; 3]], n: usize, seed: u64) -> Result<GraspSet> {
        self.sample_guided(cloud, &SamplerOptions::ancestral(n, seed), None)
    }

    fn iterative(&self) -> Option<&dyn IterativeGenerator> {
        Some(self)
    }
}

impl IterativeGenerator for SceneDiffuserLike {
    fn sample_guided(
        &self,
        cloud: &[[f64; 3]],
        opts: &SamplerOptions,
        guidance: Option<&dyn Guidance>,
    ) -> Result<GraspSet> {
        check_cloud(cloud, self.net.cfg.cloud_points)?;
        let (c, points) = normalise_cloud(&self.normaliser, cloud);
        let object = self.net.encode(&points)?;
        let ddpm = self.net.cfg.diffusion.ddpm()?;
        let predict = |x: &[f32], t: &[usize]| -> Result<Vec<f32>> {
            model::predict_in_chunks(x, t, |x, t| {
                Ok(self
                    .net
                    .predict_noise(&object, x, t)?
                    .flatten_all()?
                    .to_vec1::<f32>()?)
            })
        };
        model::sample_grasps(&ddpm, &self.normaliser, c, opts, guidance, &predict)
    }
}
