//! Reporting of training progress: the crate prints nothing itself; callers pass a
//! [`TrainObserver`] (the binary's progress bar, [`Silent`] for tests and scripts).

use crate::trainer::StepReport;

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

/// Reports nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl TrainObserver for Silent {
    fn start(&mut self, _: usize, _: usize) {}
    fn step(&mut self, _: &StepReport) {}
    fn checkpoint(&mut self, _: usize, _: &std::path::Path) {}
    fn finish(&mut self) {}
}
