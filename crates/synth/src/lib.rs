//! Grasp synthesis for GAGrasp's training set: the DexGraspNet / DFC energy over a hand and an object
//! SDF, palm-facing initialisation, two optimisers (annealing with gradient proposals, Adam with
//! restarts), acceptance by the physics evaluator (`isaac`, clean `strict`, and `strict` again under perturbations:
//! the grasp must hold with margin), de-duplication,
//! and a resumable, shardable job writing the MultiDex layout, the project's JSON and a manifest.

pub mod accept;
pub mod dataset;
pub mod energy;
mod error;
pub mod field;
pub mod init;
pub mod job;
pub mod margin;
pub mod neighbours;
pub mod object_points;
pub mod optim;
pub mod pipeline;
pub mod polish;
pub mod synth_hand;

pub use accept::{
    dedup, near_duplicate, Acceptance, AcceptanceConfig, DedupThresholds, EngineJudgement,
    Judgement, SimVerdict, Verdicts,
};
pub use dataset::{Manifest, ObjectEntry};
pub use energy::{EnergyTerms, EnergyWeights, GraspEnergy};
pub use error::{Result, SynthError};
pub use field::TrilinearField;
pub use init::{InitConfig, Initializer};
pub use job::{JobConfig, ObjectTask, SynthJob};
pub use margin::{MarginConfig, MarginRecord};
pub use neighbours::{NeighbourSearch, Parents};
pub use object_points::ObjectPoints;
pub use optim::{AdamOptimizer, Annealer, Optimizer};
pub use polish::{polish, polish_all, polish_best, polish_set, PolishConfig, PolishTarget};
pub use synth_hand::{ContactRule, SynthHand};
