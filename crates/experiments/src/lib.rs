//! The paper's experiments (Figure 3, Table I) over GAGrasp and the baselines, on the project's
//! own evaluator and synthesised dataset: [`run`] runs one and writes a Markdown report with PNG
//! plots; [`setup`] turns an [`ExperimentJob`] (`gagrasp experiment`) into a [`Setup`] and runs it.

pub mod bars;
pub mod error;
pub mod ledger;
pub mod models;
pub mod objects;
pub mod plot;
pub mod pose;
pub mod probe;
pub mod report;
pub mod run;
pub mod score;
pub mod setup;

pub use error::{ExperimentError, Result};
pub use run::{run, Experiment, Hooks, Setup};
pub use score::{score, ObjectScore, Score, Scoring};
pub use setup::{run_experiment, ExperimentJob, ExperimentOutcome};
