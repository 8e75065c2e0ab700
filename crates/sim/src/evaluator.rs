//! The evaluator: validates each grasp, runs the squeeze, settle and pushes in its own world, and
//! measures penetration and contacts. Grasps run in parallel (rayon); each world is stepped on one
//! thread from the same inputs, so results do not depend on the thread count.

use hand::HandModel;
use rayon::prelude::*;

use crate::contact::{SurfaceContact, CONTACT_DISTANCE};
use crate::error::{Result, SimError};
use crate::frame::SceneGrasp;
use crate::mjcf::{Actuation, GraspWorld, Mjcf};
use crate::object::ObjectModel;
use crate::physics::{Engine, Physics};
use crate::protocol::{Protocol, ProtocolParams};
use crate::report::{EvalReport, GraspReport};
use crate::rig::HandRig;
use crate::scene::Scene;
use crate::squeeze::squeeze_targets;
use crate::trial::{push_test, settle, PushOutcome, Pushes, SettleMotion};

use hand::JOINT_LIMIT_TOLERANCE;
/// Smallest accepted norm of each 6D rotation column.
pub const MIN_ROT6D_NORM: f64 = 1e-6;

/// A grasp evaluator for one hand, one protocol variant and one physics engine.
pub struct Evaluator {
    params: ProtocolParams,
    hand: HandModel,
    rig: HandRig,
    engine: Engine,
}

/// Everything measured for one valid grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspOutcome {
    pub settle: SettleMotion,
    pub push: PushOutcome,
    pub penetration_mm: f64,
    pub contacts: usize,
    /// The drive targets the squeeze produced.
    pub targets: Vec<f64>,
}

impl Evaluator {
    /// An evaluator of `protocol` with `push_steps` steps per direction.
    pub fn new(protocol: Protocol, push_steps: usize, hand: HandModel) -> Result<Self> {
        Self::with_params(protocol.params(push_steps), hand)
    }

    /// An evaluator with explicit parameters (for studies that vary one of them).
    pub fn with_params(params: ProtocolParams, hand: HandModel) -> Result<Self> {
        if params.push_steps == 0 {
            return Err(SimError::InvalidArgument(
                "steps per direction must be at least 1".into(),
            ));
        }
        let rig = HandRig::new(&hand)?;
        Ok(Evaluator {
            params,
            hand,
            rig,
            engine: Engine::Rapier,
        })
    }

    /// The same evaluator on `engine` (Rapier by default); fails when this build lacks it.
    pub fn on(self, engine: Engine) -> Result<Self> {
        engine.check_available()?;
        Ok(Evaluator { engine, ..self })
    }

    /// The physics engine in use.
    pub fn engine(&self) -> Engine {
        self.engine
    }

    /// The report of `per_grasp` (rows this evaluator made).
    pub fn report(&self, per_grasp: Vec<GraspReport>) -> EvalReport {
        EvalReport::new(&self.params, self.engine, per_grasp)
    }

    /// The hand's rigid bodies.
    pub fn rig(&self) -> &HandRig {
        &self.rig
    }

    /// The parameters in use.
    pub fn params(&self) -> &ProtocolParams {
        &self.params
    }

    /// The hand.
    pub fn hand(&self) -> &HandModel {
        &self.hand
    }

    /// Checks a grasp vector: length, finiteness, a usable 6D rotation, joints within their limits up to
    /// [`JOINT_LIMIT_TOLERANCE`]. Returns it with the joints on the evaluation grid
    /// ([`crate::grid`]) and clamped into their limits.
    pub fn validate(&self, index: usize, grasp: &[f64]) -> Result<Vec<f64>> {
        let fault = |message: String| SimError::Grasp { index, message };
        let d = self.hand.grasp_dim();
        if grasp.len() != d {
            return Err(fault(format!(
                "{} floats, expected {d} ([t 3, r6 6, q {}])",
                grasp.len(),
                self.hand.dof()
            )));
        }
        if let Some(k) = grasp.iter().position(|v| !v.is_finite()) {
            return Err(fault(format!("value {k} is not finite ({})", grasp[k])));
        }
        for (c, col) in [&grasp[3..6], &grasp[6..9]].iter().enumerate() {
            let norm = col.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm < MIN_ROT6D_NORM {
                return Err(fault(format!("6D rotation column {c} has norm {norm:.3e}")));
            }
        }
        let limits = self.hand.limits();
        if let Some((j, q, lo, hi)) = limits.beyond_tolerance(&grasp[9..]) {
            return Err(fault(format!(
                "joint {} = {q:.4} is outside its limits [{lo:.4}, {hi:.4}] by more than {JOINT_LIMIT_TOLERANCE}",
                self.hand.joint_names()[j]
            )));
        }
        let mut g = grasp.to_vec();
        crate::grid::joints(&mut g[9..]);
        limits.clamp(&mut g[9..]);
        Ok(g)
    }

    /// Runs the whole test on one validated grasp (in the object's input frame).
    pub fn run(&self, object: &ObjectModel, grasp: &[f64]) -> Result<GraspOutcome> {
        let (grasp, contact, targets) = self.squeezed(object, grasp)?;
        let (settle, push) = match self.engine {
            Engine::Rapier => self.trial(
                object,
                Scene::with_hand(
                    &self.params,
                    object,
                    &self.hand,
                    &self.rig,
                    &grasp,
                    &targets,
                )?,
            ),
            #[cfg(feature = "mujoco")]
            Engine::Mujoco => self.trial(
                object,
                crate::mujoco::MjScene::with_hand(&self.world(object, &grasp, &targets))?,
            ),
            #[cfg(not(feature = "mujoco"))]
            Engine::Mujoco => return Err(Engine::Mujoco.unavailable()),
        };
        Ok(GraspOutcome {
            settle,
            push,
            penetration_mm: contact.penetration_mm(),
            contacts: contact.links_within(CONTACT_DISTANCE),
            targets,
        })
    }

    /// A validated grasp (input frame) in the scene frame, its surface contact and its squeeze's
    /// drive targets.
    fn squeezed(
        &self,
        object: &ObjectModel,
        grasp: &[f64],
    ) -> Result<(SceneGrasp, SurfaceContact, Vec<f64>)> {
        let grasp = object.frame().grasp(grasp, self.hand.decoding());
        let cutoff = CONTACT_DISTANCE.max(self.params.squeeze.contact_distance);
        let contact = SurfaceContact::measure(&self.hand, object, &grasp, cutoff)?;
        let targets = squeeze_targets(&self.params.squeeze, &self.hand, &grasp, &contact)?;
        Ok((grasp, contact, targets))
    }

    /// The MuJoCo scene (MJCF, [`crate::mjcf`]) of one grasp (input frame, checked as
    /// [`Evaluator::validate`] does) with MuJoCo's own position actuators aiming at the squeeze
    /// targets: what `gagrasp export-mjcf` writes. Needs no MuJoCo library.
    pub fn mjcf(&self, object: &ObjectModel, index: usize, grasp: &[f64]) -> Result<Mjcf> {
        let (grasp, _, targets) = self.squeezed(object, &self.validate(index, grasp)?)?;
        let title = format!(
            "gagrasp: {} grasp {index}, protocol {}",
            object.name(),
            self.params.protocol.name()
        );
        let world = self.world(object, &grasp, &targets);
        crate::mjcf::grasp_scene(&world, Actuation::Position, &title)
    }

    /// The world of one grasp on `object`, as the MJCF scene reads it.
    fn world<'a>(
        &'a self,
        object: &'a ObjectModel,
        grasp: &'a SceneGrasp,
        targets: &'a [f64],
    ) -> GraspWorld<'a> {
        GraspWorld {
            params: &self.params,
            object,
            hand: &self.hand,
            rig: &self.rig,
            grasp,
            targets,
        }
    }

    /// Settles `scene` and runs its pushes.
    fn trial(&self, object: &ObjectModel, mut scene: impl Physics) -> (SettleMotion, PushOutcome) {
        let settled = settle(&self.params, &mut scene);
        let push = push_test(&self.params, object, &mut scene, Pushes::UntilFailure);
        (settled, push)
    }

    /// [`Evaluator::run`], with a panic inside the physics engine or a simulation that diverged
    /// (a non-finite object state) turned into the grasp's error.
    fn run_guarded(
        &self,
        object: &ObjectModel,
        index: usize,
        grasp: &[f64],
    ) -> Result<GraspOutcome> {
        let fault = |message: String| SimError::Grasp { index, message };
        let outcome =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.run(object, grasp)))
                .map_err(|payload| {
                let reason = payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "no message".into());
                fault(format!("the physics engine failed: {reason}"))
            })??;
        let run = &outcome.push;
        let diverged = object.frame().loads()[..run.pushes_run]
            .iter()
            .any(|&(k, _)| !(run.displacement_m[k].is_finite() && run.rotation_deg[k].is_finite()));
        if diverged {
            return Err(fault(
                "the simulation diverged (non-finite object state)".into(),
            ));
        }
        Ok(outcome)
    }

    /// Evaluates one grasp into its report row; faults become the row's `error`.
    pub fn evaluate_one(&self, object: &ObjectModel, index: usize, grasp: &[f64]) -> GraspReport {
        let result = self
            .validate(index, grasp)
            .and_then(|g| Ok((self.run_guarded(object, index, &g)?, g)));
        match result {
            Ok((o, g)) => GraspReport {
                object: object.name().to_string(),
                index,
                success: o.push.success,
                clean: o.push.success && o.penetration_mm <= self.params.max_penetration_mm,
                displacement_m: o.push.displacement_m,
                rotation_deg: o.push.rotation_deg,
                pushes_run: o.push.pushes_run,
                settle: Some(o.settle),
                penetration_mm: o.penetration_mm,
                contacts: o.contacts,
                joints: g[9..].to_vec(),
                error: None,
            },
            Err(e) => GraspReport::failed(object.name(), index, e.to_string()),
        }
    }

    /// Evaluates `grasps` (a [`hand::GraspSet`], or raw rows of any length, each checked by
    /// [`Evaluator::evaluate_one`]; indexed from `first_index`) on `object` in parallel, in input
    /// order.
    pub fn evaluate<G: AsRef<[f64]> + Sync>(
        &self,
        object: &ObjectModel,
        grasps: impl IntoIterator<Item = G>,
        first_index: usize,
    ) -> Vec<GraspReport> {
        let rows: Vec<G> = grasps.into_iter().collect();
        rows.par_iter()
            .enumerate()
            .map(|(k, g)| self.evaluate_one(object, first_index + k, g.as_ref()))
            .collect()
    }
}
