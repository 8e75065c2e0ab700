//! `FfhnetLike`: FFHNet's grasp generator (Mayer et al. 2022, FFHGenerator; Mayer et al. 2022), a
//! conditional VAE on basis-point-set features of the object cloud, for the project's 33-D grasp
//! in GAGrasp's normalised centroid frame.
//!
//! * object: `f = BPS(O)` ([`crate::bps`]), `K` distances;
//! * encoder: `h_1 = RB([f, x])`, `h_2 = RB([h_1, f, x])`, `mu = W_mu h_2`, `log sigma^2 = W_s h_2`;
//! * decoder: `h_1 = RB([f, z])`, `h_2 = RB([h_1, f, z])`, `x_hat = W_out h_2`, with
//!   `RB(u) = LReLU(S(u) + LN(W_2 LReLU(LN(W_1 u))))`, `S(u) = LReLU(W_3 u)` (or `u` when the
//!   widths agree), LeakyReLU slope 0.2;
//! * loss per grasp: `sum_i w_i (x_hat_i - x_i)^2 + beta KL(N(mu, sigma^2) || N(0, I))`, with the
//!   weights of FFHNet's loss in physical units (translation 100 / m^2, rotation 1, joints
//!   10 / rad^2) pulled into the normalised frame by the normaliser's Jacobian and divided by the
//!   size `n_g` of the group (3, 6, 24), `w_i = w_g(i) J_ii^2 / n_g(i)`: FFHNet's terms are
//!   `MSELoss`es, means over a group's coordinates, while its KL is summed over the latent. Summed
//!   groups (the first version here) weighed the reconstruction 10-20 times more against the KL;
//!   the encoder then spread its means to |mu| ~ 3 with sigma ~ 0.1, far outside the prior, and
//!   decoding prior samples gave near-mean grasps (spread 0.6 against the data's 2.4, in the
//!   normalised frame; joint diversity 0.005 rad);
//! * optional random-pose augmentation: each batch object is rotated about its centroid by a
//!   uniform random rotation, cloud and grasps together, and its BPS recomputed;
//! * sampling: `z ~ N(0, I)` as FFHNet does, or `z ~ N(m, C)` when the checkpoint carries a
//!   [`LatentPrior`] fitted to the aggregate posterior (`examples/ffhnet_latent.rs --write`;
//!   training does not fit one), `x = decoder(f, z)`, rotation re-orthonormalised.
//!
//! Deviations from FFHNet: BatchNorm -> LayerNorm (batch-independent: a grasp's sample does not
//! depend on what is sampled beside it) and no input BatchNorm (BPS distances are in the
//! normalised frame and the grasp is normalised, both of order one); one 33-wide output head
//! (translation, 6-D rotation, 24 joints) instead of three; whole-object clouds rotated at
//! random instead of FFHNet's several single-view partial clouds per object.

use crate::bps::BasisPointSet;
use crate::error::{BaselineError, Result};
use crate::frame::{normalise_cloud, random_rotation, rotate_cloud, rotate_grasp};
use crate::generator::{check_cloud, GraspGenerator};
use crate::latent_prior::LatentPrior;
use crate::layers::Norm;
use candle_core::{DType, Device, Module, Tensor, Var, D};
use candle_nn::{linear, Linear, VarBuilder};
use hand::GraspSet;
use model::data::ObjectGrasps;
use model::normalise::grasp_len;
use model::GraspNormaliser;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// LeakyReLU slope of FFHNet's residual blocks.
const LEAKY_SLOPE: f64 = 0.2;
/// Grasps decoded together when sampling.
const SAMPLE_BATCH: usize = 256;
/// Random rotations per training object when fitting the latent prior of an augmented model.
const PRIOR_ROTATIONS: usize = 4;

/// Sizes and loss weights of the FFHNet-like cVAE.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FfhnetConfig {
    /// Hand joints (24).
    pub joints: usize,
    /// Object cloud points.
    pub cloud_points: usize,
    /// Basis points `K` (FFHNet: 4096).
    pub basis_points: usize,
    /// Radius of the basis ball, metres.
    pub basis_radius: f64,
    /// Seed of the basis points.
    pub basis_seed: u64,
    /// Latent dimension (FFHNet: 5).
    pub latent: usize,
    /// Output width of the residual blocks (FFHNet: 512).
    pub width: usize,
    /// Hidden width inside a residual block (FFHNet: 256).
    pub hidden: usize,
    /// Rotate each training object and its grasps by a uniform random rotation.
    pub augment: bool,
    /// `beta` (FFHNet: 5e-3).
    pub kl_weight: f64,
    /// Translation loss weight on the mean over its 3 coordinates, per square metre (FFHNet: 100).
    pub translation_weight: f64,
    /// Rotation loss weight on the mean over the 6-D columns (FFHNet: 1 on the matrix).
    pub rotation_weight: f64,
    /// Joint loss weight on the mean over the joints, per square radian (FFHNet: 10).
    pub joint_weight: f64,
}

impl FfhnetConfig {
    /// FFHNet's sizes (Mayer et al. 2022): 4096 basis points, latent 5, blocks 256 -> 512, its loss
    /// weights, random-pose augmentation on; 13.99 M parameters. The basis ball has radius
    /// 0.15 m about the cloud centroid: 51 of the 56 MultiDex objects lie inside it (largest
    /// vertex distance from the vertex mean: median 0.071 m, hammer 0.233 m).
    pub fn ffhnet() -> Self {
        Self {
            joints: 24,
            cloud_points: 2048,
            basis_points: 4096,
            basis_radius: 0.15,
            basis_seed: 13,
            latent: 5,
            width: 512,
            hidden: 256,
            augment: true,
            kl_weight: 5e-3,
            translation_weight: 100.0,
            rotation_weight: 1.0,
            joint_weight: 10.0,
        }
    }

    /// A tiny model for tests on clouds of `cloud_points` points.
    pub fn tiny(cloud_points: usize) -> Self {
        Self {
            cloud_points,
            basis_points: 64,
            width: 64,
            hidden: 32,
            ..Self::ffhnet()
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        let sizes = [
            self.cloud_points,
            self.basis_points,
            self.latent,
            self.width,
            self.hidden,
        ];
        if sizes.contains(&0) {
            return Err(BaselineError::config(
                "ffhnet config",
                format!("sizes must be positive: {sizes:?}"),
            ));
        }
        let weights = [
            self.basis_radius,
            self.kl_weight,
            self.translation_weight,
            self.rotation_weight,
            self.joint_weight,
        ];
        if weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) || self.basis_radius == 0.0 {
            return Err(BaselineError::config(
                "ffhnet config",
                format!(
                    "radius and loss weights must be finite and >= 0 (radius > 0): {weights:?}"
                ),
            ));
        }
        Ok(())
    }
}

/// FFHNet's residual block with LayerNorm.
#[derive(Clone, Debug)]
struct ResBlock {
    fc1: Linear,
    ln1: Norm,
    fc2: Linear,
    ln2: Norm,
    skip: Option<Linear>,
}

impl ResBlock {
    fn new(vb: VarBuilder, input: usize, output: usize, hidden: usize) -> Result<Self> {
        Ok(Self {
            fc1: linear(input, hidden, vb.pp("fc1"))?,
            ln1: Norm::new(vb.pp("ln1"), hidden, 1)?,
            fc2: linear(hidden, output, vb.pp("fc2"))?,
            ln2: Norm::new(vb.pp("ln2"), output, 1)?,
            skip: if input == output {
                None
            } else {
                Some(linear(input, output, vb.pp("fc3"))?)
            },
        })
    }

    fn forward(&self, u: &Tensor) -> Result<Tensor> {
        let leaky = |t: &Tensor| candle_nn::ops::leaky_relu(t, LEAKY_SLOPE);
        let h = leaky(&self.ln1.forward(&self.fc1.forward(u)?)?)?;
        let h = self.ln2.forward(&self.fc2.forward(&h)?)?;
        let s = match &self.skip {
            Some(l) => leaky(&l.forward(u)?)?,
            None => u.clone(),
        };
        Ok(leaky(&(s + h)?)?)
    }
}

/// Two residual blocks with the input concatenated to the second one's input.
#[derive(Clone, Debug)]
struct Trunk {
    rb1: ResBlock,
    rb2: ResBlock,
}

impl Trunk {
    fn new(vb: VarBuilder, input: usize, cfg: &FfhnetConfig) -> Result<Self> {
        Ok(Self {
            rb1: ResBlock::new(vb.pp("rb1"), input, cfg.width, cfg.hidden)?,
            rb2: ResBlock::new(vb.pp("rb2"), cfg.width + input, cfg.width, cfg.hidden)?,
        })
    }

    fn forward(&self, u: &Tensor) -> Result<Tensor> {
        let h = self.rb1.forward(u)?;
        self.rb2.forward(&Tensor::cat(&[&h, u], D::Minus1)?)
    }
}

/// `KL(N(mu, diag exp(logvar)) || N(0, I)) = -1/2 sum_j (1 + logvar_j - mu_j^2 - exp(logvar_j))`
/// per row of `mu, logvar [B, D]`: a `[B]` tensor.
pub fn kl_divergence(mu: &Tensor, logvar: &Tensor) -> Result<Tensor> {
    let inner = ((logvar + 1.0)? - mu.sqr()?)?.sub(&logvar.exp()?)?;
    Ok((inner.sum(D::Minus1)? * -0.5)?)
}

/// The cVAE network.
#[derive(Clone, Debug)]
pub struct FfhnetNet {
    cfg: FfhnetConfig,
    basis: BasisPointSet,
    encoder: Trunk,
    mu: Linear,
    logvar: Linear,
    decoder: Trunk,
    output: Linear,
    /// `w_i` of the reconstruction loss, `[1, d]`.
    weights: Tensor,
}

impl FfhnetNet {
    /// Builds the network under `vb` (prefixes `encoder.{rb1,rb2}`, `mu`, `logvar`,
    /// `decoder.{rb1,rb2}`, `output`); the basis ball radius is converted to the network frame.
    pub fn new(vb: VarBuilder, cfg: &FfhnetConfig, norm: &GraspNormaliser) -> Result<Self> {
        cfg.validate()?;
        if norm.joints() != cfg.joints {
            return Err(BaselineError::config(
                "ffhnet",
                format!(
                    "the normaliser has {} joints, the config {}",
                    norm.joints(),
                    cfg.joints
                ),
            ));
        }
        let d = grasp_len(cfg.joints);
        let k = cfg.basis_points;
        let basis = BasisPointSet::new(k, cfg.basis_radius / norm.length_scale, cfg.basis_seed)?;
        let jac = norm.jacobian_diagonal();
        let weights: Vec<f32> = jac
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let (w, n) = match i {
                    0..3 => (cfg.translation_weight, 3.0),
                    3..9 => (cfg.rotation_weight, 6.0),
                    _ => (cfg.joint_weight, cfg.joints as f64),
                };
                (w * j * j / n) as f32
            })
            .collect();
        Ok(Self {
            basis,
            encoder: Trunk::new(vb.pp("encoder"), k + d, cfg)?,
            mu: linear(cfg.width, cfg.latent, vb.pp("mu"))?,
            logvar: linear(cfg.width, cfg.latent, vb.pp("logvar"))?,
            decoder: Trunk::new(vb.pp("decoder"), k + cfg.latent, cfg)?,
            output: linear(cfg.width, d, vb.pp("output"))?,
            weights: Tensor::from_vec(weights, (1, d), &Device::Cpu)?,
            cfg: cfg.clone(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &FfhnetConfig {
        &self.cfg
    }

    /// The basis point set (network frame).
    pub fn basis(&self) -> &BasisPointSet {
        &self.basis
    }

    /// The BPS features of a normalised cloud as a `[1, K]` tensor.
    pub fn encode(&self, cloud: &[[f32; 3]]) -> Result<Tensor> {
        let f = self.basis.features(cloud)?;
        Ok(Tensor::from_vec(
            f,
            (1, self.cfg.basis_points),
            &Device::Cpu,
        )?)
    }

    fn repeat(bps: &Tensor, b: usize) -> Result<Tensor> {
        Ok(bps.broadcast_as((b, bps.dim(1)?))?.contiguous()?)
    }

    /// `(mu, logvar)`, each `[B, latent]`, of grasps `x [B, d]` given the features `bps [1, K]`.
    pub fn encode_grasps(&self, bps: &Tensor, x: &Tensor) -> Result<(Tensor, Tensor)> {
        let b = x.dim(0)?;
        let h = self
            .encoder
            .forward(&Tensor::cat(&[&Self::repeat(bps, b)?, x], 1)?)?;
        Ok((self.mu.forward(&h)?, self.logvar.forward(&h)?))
    }

    /// `x_hat [B, d]` of latents `z [B, latent]` given the features `bps [1, K]`.
    pub fn decode(&self, bps: &Tensor, z: &Tensor) -> Result<Tensor> {
        let b = z.dim(0)?;
        let h = self
            .decoder
            .forward(&Tensor::cat(&[&Self::repeat(bps, b)?, z], 1)?)?;
        Ok(self.output.forward(&h)?)
    }

    /// The summed per-grasp loss `sum_b [sum_i w_i (x_hat - x)^2 + beta KL]` of grasps
    /// `x [B, d]` with the reparameterisation noise `noise [B, latent]`
    /// (`z = mu + exp(logvar / 2) noise`); also returns the reconstruction and KL sums.
    pub fn loss(&self, bps: &Tensor, x: &Tensor, noise: &Tensor) -> Result<VaeLoss> {
        let (mu, logvar) = self.encode_grasps(bps, x)?;
        let z = (&mu + (logvar.affine(0.5, 0.0)?.exp()? * noise)?)?;
        let x_hat = self.decode(bps, &z)?;
        let rec = (x_hat - x)?
            .sqr()?
            .broadcast_mul(&self.weights)?
            .sum_all()?;
        let kl = kl_divergence(&mu, &logvar)?.sum_all()?;
        let total = (&rec + (&kl * self.cfg.kl_weight)?)?;
        Ok(VaeLoss { total, rec, kl })
    }
}

/// The summed cVAE loss terms of a batch.
#[derive(Clone, Debug)]
pub struct VaeLoss {
    /// `rec + beta kl`.
    pub total: Tensor,
    /// `sum_b sum_i w_i (x_hat_i - x_i)^2`.
    pub rec: Tensor,
    /// `sum_b KL(N(mu, sigma^2) || N(0, I))`.
    pub kl: Tensor,
}

/// The FFHNet-like generator: network, normaliser, parameters.
#[derive(Clone, Debug)]
pub struct FfhnetLike {
    name: String,
    net: FfhnetNet,
    normaliser: GraspNormaliser,
    params: Vec<(String, Var)>,
    prior: Option<LatentPrior>,
}

impl FfhnetLike {
    /// A freshly initialised model (parameters drawn from `seed`).
    pub fn new(
        name: &str,
        cfg: &FfhnetConfig,
        normaliser: &GraspNormaliser,
        seed: u64,
    ) -> Result<Self> {
        let store = gatr::ParamStore::new(seed);
        let net = FfhnetNet::new(store.var_builder(DType::F32, &Device::Cpu), cfg, normaliser)?;
        Ok(Self {
            name: name.to_string(),
            net,
            normaliser: normaliser.clone(),
            params: model::checkpoint::sorted_params(store.var_map())?,
            prior: None,
        })
    }

    /// The latent prior sampling draws from (`None`: `N(0, I)`).
    pub fn latent_prior(&self) -> Option<&LatentPrior> {
        self.prior.as_ref()
    }

    /// Sets the latent prior after checking its dimension.
    pub fn set_latent_prior(&mut self, prior: Option<LatentPrior>) -> Result<()> {
        if let Some(p) = &prior {
            p.validate(self.net.cfg.latent)?;
        }
        self.prior = prior;
        Ok(())
    }

    /// Fits the latent prior to the aggregate posterior of every grasp of `objects` (with
    /// augmentation on: each object under [`PRIOR_ROTATIONS`] random rotations drawn from
    /// `seed`, as training saw them) and sets it.
    pub fn fit_latent_prior(&mut self, objects: &[ObjectGrasps], seed: u64) -> Result<()> {
        let mut rng = <ChaCha8Rng as rand::SeedableRng>::seed_from_u64(seed);
        let (mut means, mut variances) = (Vec::new(), Vec::new());
        let d = grasp_len(self.net.cfg.joints);
        let views = if self.net.cfg.augment {
            PRIOR_ROTATIONS
        } else {
            1
        };
        for object in objects.iter().filter(|o| !o.grasps.is_empty()) {
            for _ in 0..views {
                let grasps: Vec<&[f32]> = object.grasps.iter().map(Vec::as_slice).collect();
                let (cloud, grasps) = self.training_view(&object.cloud, &grasps, &mut rng);
                let bps = self.net.encode(&cloud)?;
                let x = Tensor::from_vec(grasps, (object.grasps.len(), d), &Device::Cpu)?;
                let (mu, logvar) = self.net.encode_grasps(&bps, &x)?;
                let rows = |t: Tensor| t.to_dtype(DType::F64)?.to_vec2::<f64>();
                means.extend(rows(mu)?);
                variances.extend(rows(logvar.exp()?)?);
            }
        }
        self.prior = Some(LatentPrior::fit(&means, &variances)?);
        Ok(())
    }

    /// The network.
    pub fn net(&self) -> &FfhnetNet {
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

    /// One object as training sees it: with augmentation on, the cloud and the (flattened) grasps
    /// rotated by a uniform random rotation drawn from `rng`; otherwise as they are.
    fn training_view(
        &self,
        cloud: &[[f32; 3]],
        grasps: &[&[f32]],
        rng: &mut ChaCha8Rng,
    ) -> (Vec<[f32; 3]>, Vec<f32>) {
        if self.net.cfg.augment {
            let r = random_rotation(rng);
            (
                rotate_cloud(&r, cloud),
                grasps.iter().flat_map(|g| rotate_grasp(&r, g)).collect(),
            )
        } else {
            (cloud.to_vec(), grasps.concat())
        }
    }

    /// The summed loss of grasps `x0` of one object (normalised cloud `cloud`); with
    /// augmentation on, object and grasps are first rotated by a uniform random rotation drawn
    /// from `rng`, which also draws the reparameterisation noise. Returns the sum and the number
    /// of grasps.
    pub fn object_loss(
        &self,
        cloud: &[[f32; 3]],
        x0: &[&[f32]],
        rng: &mut ChaCha8Rng,
    ) -> Result<(Tensor, usize)> {
        let d = grasp_len(self.net.cfg.joints);
        let (cloud, grasps) = self.training_view(cloud, x0, rng);
        let b = x0.len();
        let noise: Vec<f32> = (0..b * self.net.cfg.latent)
            .map(|_| rng.sample(rand_distr::StandardNormal))
            .collect();
        let bps = self.net.encode(&cloud)?;
        let x = Tensor::from_vec(grasps, (b, d), &Device::Cpu)?;
        let noise = Tensor::from_vec(noise, (b, self.net.cfg.latent), &Device::Cpu)?;
        Ok((self.net.loss(&bps, &x, &noise)?.total, b))
    }
}

impl GraspGenerator for FfhnetLike {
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
        check_cloud(cloud, 1)?;
        let (c, points) = normalise_cloud(&self.normaliser, cloud);
        let bps = self.net.encode(&points)?;
        let latent = self.net.cfg.latent;
        let d = grasp_len(self.net.cfg.joints);
        let mut rng = <ChaCha8Rng as rand::SeedableRng>::seed_from_u64(seed);
        let mut out = GraspSet::new(self.net.cfg.joints);
        let mut left = n;
        while left > 0 {
            let b = left.min(SAMPLE_BATCH);
            left -= b;
            let z: Vec<f32> = match &self.prior {
                Some(p) => (0..b)
                    .flat_map(|_| p.sample(&mut rng))
                    .map(|v| v as f32)
                    .collect(),
                None => (0..b * latent)
                    .map(|_| rng.sample(rand_distr::StandardNormal))
                    .collect(),
            };
            let z = Tensor::from_vec(z, (b, latent), &Device::Cpu)?;
            let x = self.net.decode(&bps, &z)?.flatten_all()?.to_vec1::<f32>()?;
            if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                return Err(BaselineError::non_finite(
                    "sample",
                    format!("grasp {}, component {}", i / d, i % d),
                ));
            }
            for g in x.chunks_exact(d) {
                out.push(&self.normaliser.decode_sample(g, c))?;
            }
        }
        Ok(out)
    }
}
