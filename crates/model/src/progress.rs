//! Reporting of training and sampling progress: the crate prints nothing itself; callers pass a
//! [`TrainObserver`] or a [`SampleProgress`] (the binary's progress bars, [`Silent`] for tests
//! and scripts).

/// Receives training progress.
pub trait TrainObserver {
    /// Training runs from update `first` to `total`.
    fn start(&mut self, first: usize, total: usize);
    /// One update finished.
    fn step(&mut self, report: &StepReport);
    /// A checkpoint was written after `step` updates.
    fn checkpoint(&mut self, step: usize, dir: &std::path::Path);
    /// Training ended.
    fn finish(&mut self);
}

/// Receives sampling progress, batch by batch ([`crate::Sampler::sample_observed`]).
pub trait SampleProgress {
    /// `total` grasps are to be sampled.
    fn start(&self, _total: usize) {}
    /// `done` grasps are sampled so far.
    fn sampled(&self, _done: usize) {}
    /// Sampling ended.
    fn finish(&self) {}
}

/// Reports nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl SampleProgress for Silent {}

impl TrainObserver for Silent {
    fn start(&mut self, _: usize, _: usize) {}
    fn step(&mut self, _: &StepReport) {}
    fn checkpoint(&mut self, _: usize, _: &std::path::Path) {}
    fn finish(&mut self) {}
}

/// One update's figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// Updates done after this one (1-based).
    pub step: usize,
    pub loss: f64,
    pub lr: f64,
    /// Before clipping.
    pub grad_norm: f64,
    /// Wall time of the update.
    pub seconds: f64,
    /// The clean-grasp loss's figures, when training with it.
    pub clean: Option<CleanStepReport>,
}

/// One update's clean-grasp loss ([`crate::clean_loss`]): means over the grasps it evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CleanStepReport {
    /// `L_clean`.
    pub loss: f64,
    /// Mean energy of the clean estimates.
    pub energy: f64,
    /// Mean deepest hand point inside the object at the clean estimates (m).
    pub penetration: f64,
    /// Clean estimates left out for a non-finite energy.
    pub skipped: usize,
}
