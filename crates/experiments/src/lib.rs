//! The paper's experiments (Figure 3, Table I) over GAGrasp and the baselines, on the project's
//! own evaluator and synthesised dataset: [`run`] runs one and writes a Markdown report with PNG
//! plots; [`cli`] is `gagrasp experiment`.

pub mod cli;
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

pub use error::{ExperimentError, Result};
pub use run::{run, Experiment, Setup};
pub use score::{score, ObjectScore, Score, Scoring};
