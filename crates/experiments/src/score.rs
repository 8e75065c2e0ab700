//! Scoring a generator on objects: sample (optionally guided, optionally in random poses), then
//! both evaluator variants, diversity, penetration, contacts, and the grasp type.
//!
//! Grasp type (the lambda sweep's "precision vs power"): a grasp is *fingertip-only* when every
//! hand link within 5 mm of the object (the protocol's contact distance, docs/protocol.md) is a
//! distal phalanx.

use crate::error::{ExperimentError, Result};
use crate::objects::TestObject;
use crate::pose::RigidTransform;
use baselines::GraspGenerator;
use hand::{GraspSet, HandModel};
use model::data::{name_hash, object_cloud};
use model::{Guidance, PhysGuidance, SamplerOptions};
use rand::SeedableRng;
use serde::Serialize;
use sim::contact::{SurfaceContact, CONTACT_DISTANCE};
use sim::{Engine, Evaluator, Progress, Protocol};
use std::sync::Arc;

/// How to score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scoring {
    /// How iterative generators sample each object's grasps (one-shot generators take only `n`
    /// and the seed); the seed is mixed with each object's name.
    pub sampling: SamplerOptions,
    /// Present the object in a random pose (seeded per object by this value), translations
    /// uniform in +-`reach` m; grasps are mapped back to the canonical frame to be evaluated.
    pub random_pose: Option<u64>,
    pub reach: f64,
    /// Show the model a single-view partial cloud (a depth camera along a direction seeded per
    /// object, 2 mm pixels; see `geom::single_view_cloud`), resampled to its point count, instead
    /// of samples of the whole surface. Guidance and evaluation still use the whole mesh.
    pub partial_view: bool,
    /// Refine the sampled grasps afterwards with `K` steps of `diffphys::refine`
    /// (`PhysConfig::refinement`, default step sizes; 0: no refinement).
    pub refine_iters: usize,
    /// Then polish them on the synthesis energy for this many steps (`synth::polish`, the
    /// `gagrasp sample` polish; 0: none).
    pub polish_steps: usize,
    /// With the polish, draw this many times `sampling.n` grasps and score the `n` of lowest
    /// final energy (`synth::PolishConfig::oversample`; 1: every grasp drawn).
    pub polish_oversample: usize,
    /// The physics engine that evaluates the grasps.
    pub engine: Engine,
}

/// What a score's key records: every setting that changes the grasps or their scores, as JSON.
/// A scoring without polish keeps the key it had before the polish existed, and Rapier's scores
/// the key they had before there were two engines.
#[derive(Serialize)]
struct ScoringKey {
    sampling: SamplerOptions,
    random_pose: Option<u64>,
    reach: f64,
    partial_view: bool,
    refine_iters: usize,
    #[serde(skip_serializing_if = "is_zero")]
    polish_steps: usize,
    #[serde(skip_serializing_if = "is_one")]
    polish_oversample: usize,
    #[serde(skip_serializing_if = "is_rapier")]
    engine: Engine,
}

fn is_zero(v: &usize) -> bool {
    *v == 0
}

fn is_one(v: &usize) -> bool {
    *v == 1
}

fn is_rapier(engine: &Engine) -> bool {
    *engine == Engine::Rapier
}

impl Scoring {
    /// Sampling with `sampling`, canonical poses, whole-surface clouds, no refinement.
    pub fn new(sampling: SamplerOptions) -> Self {
        Scoring {
            sampling,
            random_pose: None,
            reach: 0.2,
            partial_view: false,
            refine_iters: 0,
            polish_steps: 0,
            polish_oversample: 1,
            engine: Engine::Rapier,
        }
    }

    /// This scoring on the generator's raw samples: no refinement, no polish.
    pub fn raw(&self) -> Self {
        Scoring {
            refine_iters: 0,
            polish_steps: 0,
            polish_oversample: 1,
            ..*self
        }
    }

    /// The guidance weight.
    pub fn lambda(&self) -> f64 {
        self.sampling.guidance
    }

    /// This scoring with guidance weight `lambda`.
    pub fn guided(&self, lambda: f64) -> Self {
        Scoring {
            sampling: SamplerOptions {
                guidance: lambda,
                ..self.sampling
            },
            ..*self
        }
    }

    /// A stable key of the scoring (for the score ledger): the JSON of every setting that
    /// changes the grasps. Unguided scorings share one key whatever their guidance settings,
    /// which do not touch them, and DDIM's timestep spacing is part of the method
    /// ([`model::ddpm::quadratic_timesteps`]).
    pub fn key(&self) -> String {
        let unguided = SamplerOptions::ancestral(0, 0);
        let sampling = if self.sampling.guidance > 0.0 {
            self.sampling
        } else {
            SamplerOptions {
                guidance_last: unguided.guidance_last,
                guidance_clip: unguided.guidance_clip,
                guidance_penetration: unguided.guidance_penetration,
                guide_at: unguided.guide_at,
                ..self.sampling
            }
        };
        let key = ScoringKey {
            sampling,
            random_pose: self.random_pose,
            reach: self.reach,
            partial_view: self.partial_view,
            refine_iters: self.refine_iters,
            polish_steps: self.polish_steps,
            polish_oversample: if self.polish_steps > 0 {
                self.polish_oversample
            } else {
                1
            },
            engine: self.engine,
        };
        serde_json::to_string(&key).unwrap_or_default()
    }
}

/// One object's figures.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ObjectScore {
    pub object: String,
    pub diagonal_m: f64,
    pub n: usize,
    pub isaac: f64,
    pub strict: f64,
    /// Share of grasps that pass `isaac` clean: with the hand at most the protocol's
    /// `max_penetration_mm` inside the object.
    pub isaac_clean: f64,
    /// The same for `strict` (the headline).
    pub strict_clean: f64,
    pub diversity_rad: Option<f64>,
    pub penetration_mm: Option<f64>,
    pub contacts: Option<f64>,
    /// Share of grasps in contact whose contacts are all on distal phalanges.
    pub fingertip_share: Option<f64>,
    pub sample_seconds: f64,
    /// Wall time of the polish stage (0 without one).
    #[serde(default)]
    pub polish_seconds: f64,
}

/// A model's figures over the objects.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Score {
    pub model: String,
    pub per_object: Vec<ObjectScore>,
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

impl Score {
    /// Mean over objects of the `isaac` success rate.
    pub fn isaac(&self) -> f64 {
        mean(self.per_object.iter().map(|o| o.isaac)).unwrap_or(0.0)
    }
    /// Mean over objects of the `strict` success rate.
    pub fn strict(&self) -> f64 {
        mean(self.per_object.iter().map(|o| o.strict)).unwrap_or(0.0)
    }
    /// Mean over objects of the clean `isaac` success rate.
    pub fn isaac_clean(&self) -> f64 {
        mean(self.per_object.iter().map(|o| o.isaac_clean)).unwrap_or(0.0)
    }
    /// Mean over objects of the clean `strict` success rate (the headline).
    pub fn strict_clean(&self) -> f64 {
        mean(self.per_object.iter().map(|o| o.strict_clean)).unwrap_or(0.0)
    }
    /// Mean over objects of the diversity (rad).
    pub fn diversity(&self) -> Option<f64> {
        mean(self.per_object.iter().filter_map(|o| o.diversity_rad))
    }
    /// Mean over objects of the mean penetration (mm).
    pub fn penetration(&self) -> Option<f64> {
        mean(self.per_object.iter().filter_map(|o| o.penetration_mm))
    }
    /// Mean over objects of the mean contact count.
    pub fn contacts(&self) -> Option<f64> {
        mean(self.per_object.iter().filter_map(|o| o.contacts))
    }
    /// Mean over objects of the fingertip-only share.
    pub fn fingertip_share(&self) -> Option<f64> {
        mean(self.per_object.iter().filter_map(|o| o.fingertip_share))
    }
}

/// Whether link `name` is a distal phalanx (ShadowHand: `ffdistal`, ..., `thdistal`).
fn is_distal(name: &str) -> bool {
    name.to_ascii_lowercase().contains("distal")
}

/// `Some(true)` for a fingertip-only grasp, `Some(false)` for one touching with other links,
/// `None` when nothing is within the contact distance.
fn fingertip_only(hand: &HandModel, object: &TestObject, grasp: &[f64]) -> Result<Option<bool>> {
    let grasp = object.model.frame().grasp(grasp, hand.decoding());
    let contact = SurfaceContact::measure(hand, &object.model, &grasp, 2.0 * CONTACT_DISTANCE)?;
    let links = hand.tree().links();
    let mut touching = contact
        .links
        .iter()
        .zip(&contact.distances)
        .filter(|(_, &d)| d < CONTACT_DISTANCE)
        .map(|(&l, _)| is_distal(&links[l].name))
        .peekable();
    if touching.peek().is_none() {
        return Ok(None);
    }
    Ok(Some(touching.all(|d| d)))
}

/// A single-view cloud of `object` from a direction drawn with `seed`, resampled to `points`.
fn partial_cloud(object: &TestObject, points: usize, seed: u64) -> Result<Vec<[f64; 3]>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7669_6577);
    let view = RigidTransform::random(&mut rng, 0.0).apply([0.0, 0.0, 1.0]);
    let visible = geom::single_view_cloud(&object.mesh, view, points, 0.002, seed)?;
    let cloud = geom::PointCloud::new(format!("{} (single view)", object.name), visible)?;
    Ok(cloud.resample(points, seed)?)
}

fn phys_error(e: diffphys::DiffPhysError) -> ExperimentError {
    ExperimentError::Phys(e.to_string())
}

/// The signed-distance field of `object` that guidance and refinement differentiate.
fn object_field(object: &TestObject) -> Result<diffphys::ObjectField> {
    diffphys::ObjectField::from_mesh(&object.mesh, &diffphys::FieldOptions::default())
        .map_err(phys_error)
}

/// `grasps` after `iters` steps of `diffphys::refine` on `object` (`PhysConfig::refinement`); a
/// grasp the loss cannot evaluate is kept as it was.
fn refine_grasps(
    hand: &HandModel,
    object: &TestObject,
    grasps: &GraspSet,
    iters: usize,
) -> Result<GraspSet> {
    let field = object_field(object)?;
    let loss = diffphys::PhysLoss::new(&field, hand, diffphys::PhysConfig::refinement())
        .map_err(phys_error)?;
    let parsed = grasps
        .iter()
        .map(|g| hand::Grasp::from_slice(g, hand.dof()))
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(|e| ExperimentError::Input(e.to_string()))?;
    let options = diffphys::RefineOptions {
        iters,
        ..Default::default()
    };
    let refined = diffphys::refine(&loss, &parsed, &options).map_err(phys_error)?;
    let mut out = GraspSet::new(grasps.dof());
    for (r, g) in refined.into_iter().zip(grasps) {
        match r {
            Ok(o) => out.push(&o.grasp.to_vec())?,
            Err(_) => out.push(g)?,
        }
    }
    Ok(out)
}

/// Samples `scoring.sampling.n` grasps per object from `generator` and scores them.
pub fn score(
    generator: &dyn GraspGenerator,
    hand: &Arc<HandModel>,
    objects: &[TestObject],
    scoring: &Scoring,
    progress: &dyn Progress,
) -> Result<Score> {
    let lambda = scoring.lambda();
    if lambda > 0.0 && scoring.random_pose.is_some() {
        return Err(ExperimentError::Input(
            "guided sampling in random poses is not supported: score poses with lambda = 0".into(),
        ));
    }
    let evaluators = [Protocol::Isaac, Protocol::Strict].map(|p| {
        Evaluator::new(p, sim::protocol::PUSH_STEPS, (**hand).clone())
            .and_then(|e| e.on(scoring.engine))
    });
    let [isaac_eval, strict_eval] = evaluators;
    let (isaac_eval, strict_eval) = (isaac_eval?, strict_eval?);
    let mut per_object = Vec::with_capacity(objects.len());
    progress.start(objects.len(), 0);
    for (done, object) in objects.iter().enumerate() {
        progress.update(done, &format!("{}: {}", generator.name(), object.name));
        let seed = scoring.sampling.seed ^ name_hash(&object.name);
        let points = generator.cloud_points();
        let mut cloud = if scoring.partial_view {
            partial_cloud(object, points, seed)?
        } else {
            object_cloud(&object.mesh, &object.name, points, seed)
        };
        let pose = scoring.random_pose.map(|s| {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s ^ name_hash(&object.name));
            RigidTransform::random(&mut rng, scoring.reach)
        });
        if let Some(t) = &pose {
            cloud.iter_mut().for_each(|p| *p = t.apply(*p));
        }
        let start = std::time::Instant::now();
        let polish = (scoring.polish_steps > 0).then(|| synth::PolishConfig {
            steps: scoring.polish_steps,
            oversample: scoring.polish_oversample,
            ..synth::PolishConfig::default()
        });
        let opts = model::pipeline::drawn_options(
            &SamplerOptions {
                seed,
                ..scoring.sampling
            },
            polish.as_ref(),
        );
        let mut grasps = match generator.iterative() {
            Some(iterative) if lambda > 0.0 => {
                let field = object_field(object)?;
                let phys = model::pipeline::guidance_loss(opts.guidance_penetration)?;
                let loss = diffphys::PhysLoss::new(&field, hand, phys).map_err(phys_error)?;
                let guidance = PhysGuidance::new(loss);
                iterative.sample_guided(&cloud, &opts, Some(&guidance as &dyn Guidance))?
            }
            Some(iterative) => iterative.sample_guided(&cloud, &opts, None)?,
            None if lambda > 0.0 => {
                return Err(ExperimentError::Input(format!(
                    "{} samples in one shot and cannot be guided",
                    generator.name()
                )))
            }
            None => generator.sample(&cloud, opts.n, seed)?,
        };
        let sample_seconds = start.elapsed().as_secs_f64();
        if let Some(t) = &pose {
            let back = t.inverse();
            for g in grasps.iter_mut() {
                let moved = back.apply_grasp(g);
                g.copy_from_slice(&moved);
            }
        }
        if scoring.refine_iters > 0 {
            grasps = refine_grasps(hand, object, &grasps, scoring.refine_iters)?;
        }
        let start = std::time::Instant::now();
        if let Some(config) = &polish {
            grasps = model::pipeline::polish_grasps(
                hand,
                &object.mesh,
                &grasps,
                config,
                seed,
                scoring.sampling.n,
            )?;
        }
        let polish_seconds = start.elapsed().as_secs_f64();
        let isaac = isaac_eval.report(isaac_eval.evaluate(&object.model, &grasps, 0));
        let strict = strict_eval.report(strict_eval.evaluate(&object.model, &grasps, 0));
        let kinds: Vec<bool> = grasps
            .iter()
            .map(|g| fingertip_only(hand, object, g))
            .collect::<Result<Vec<_>>>()?
            .into_iter()
            .flatten()
            .collect();
        per_object.push(ObjectScore {
            object: object.name.clone(),
            diagonal_m: object.diagonal_m,
            n: grasps.len(),
            isaac: isaac.success_rate,
            strict: strict.success_rate,
            isaac_clean: isaac.clean_success_rate,
            strict_clean: strict.clean_success_rate,
            diversity_rad: isaac.diversity_rad,
            penetration_mm: isaac.penetration_mm,
            contacts: isaac.contacts,
            fingertip_share: (!kinds.is_empty())
                .then(|| kinds.iter().filter(|&&k| k).count() as f64 / kinds.len() as f64),
            sample_seconds,
            polish_seconds,
        });
    }
    progress.update(objects.len(), generator.name());
    progress.finish();
    Ok(Score {
        model: generator.name().to_string(),
        per_object,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::{GuidePoint, SamplingMethod};

    #[test]
    fn the_raw_scoring_drops_the_refinement_and_the_polish_only() {
        let base = Scoring {
            random_pose: Some(4),
            engine: Engine::Mujoco,
            ..Scoring::new(SamplerOptions::default())
        };
        let staged = Scoring {
            refine_iters: 100,
            polish_steps: 800,
            polish_oversample: 2,
            ..base
        };
        assert_eq!(staged.raw(), base);
        assert_eq!(staged.raw().key(), base.key());
    }

    #[test]
    fn every_setting_that_changes_the_grasps_changes_the_key() {
        let base = Scoring::new(SamplerOptions::default());
        // unguided scorings share a key whatever their (unused) guidance settings
        let mut unused = base;
        unused.sampling.guidance_clip = Some(0.3);
        unused.sampling.guidance_last = Some(7);
        unused.sampling.guidance_penetration = 0.1;
        unused.sampling.guide_at = GuidePoint::PredictedX0;
        assert_eq!(base.key(), unused.key());
        // scorings without a polish keep the keys they had before it existed
        assert!(!base.key().contains("polish"), "{}", base.key());
        let guided = base.guided(1.0);
        let with = |f: &dyn Fn(&mut Scoring)| {
            let mut s = guided;
            f(&mut s);
            s
        };
        let variants = [
            base,
            guided,
            with(&|s| s.sampling.guide_at = GuidePoint::PredictedX0),
            with(&|s| s.sampling.guidance_penetration = 0.1),
            with(&|s| s.sampling.guidance_clip = Some(0.3)),
            with(&|s| s.sampling.guidance_last = Some(7)),
            with(&|s| s.sampling.n = 32),
            with(&|s| s.sampling.seed = 1),
            with(&|s| s.sampling.batch = 16),
            with(&|s| s.sampling.method = SamplingMethod::Ancestral),
            with(&|s| s.sampling.method = SamplingMethod::Ddim { steps: 8, eta: 0.0 }),
            Scoring {
                refine_iters: 100,
                ..base
            },
            Scoring {
                polish_steps: 800,
                ..base
            },
            Scoring {
                polish_steps: 800,
                polish_oversample: 2,
                ..base
            },
            Scoring {
                partial_view: true,
                ..base
            },
            Scoring {
                random_pose: Some(3),
                ..base
            },
            Scoring { reach: 0.3, ..base },
            Scoring {
                engine: Engine::Mujoco,
                ..base
            },
        ];
        let keys: std::collections::HashSet<String> = variants.iter().map(Scoring::key).collect();
        assert_eq!(keys.len(), variants.len());
    }
}
