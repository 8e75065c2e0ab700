//! Errors of the experiments.

use thiserror::Error;

/// What can go wrong in an experiment.
#[derive(Debug, Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Model(#[from] model::ModelError),
    #[error(transparent)]
    Baseline(#[from] baselines::BaselineError),
    #[error(transparent)]
    Sim(#[from] sim::SimError),
    #[error(transparent)]
    Geom(#[from] geom::GeomError),
    #[error(transparent)]
    Viz(#[from] viz::VizError),
    #[error(transparent)]
    Hand(#[from] hand::HandError),
    #[error("physics loss: {0}")]
    Phys(String),
    /// A score that needs a model trained (or its training finished), asked for with `--no-train`.
    #[error("{0} has no score in the ledger and is not trained; --no-train forbids training it")]
    Untrained(String),
    /// A bad argument or input file.
    #[error("{0}")]
    Input(String),
}

/// Results of this crate.
pub type Result<T> = std::result::Result<T, ExperimentError>;
