//! Reporting of training progress: the crate prints nothing itself; callers pass a
//! [`TrainObserver`] (a progress bar with loss and ETA for the CLI, [`Silent`] for tests).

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

/// An `indicatif` progress bar: step, loss (running mean), learning rate, s/step and ETA.
#[derive(Debug, Default)]
pub struct ProgressBar {
    bar: Option<indicatif::ProgressBar>,
    mean: Option<f64>,
}

impl TrainObserver for ProgressBar {
    fn start(&mut self, first: usize, total: usize) {
        let bar = indicatif::ProgressBar::new(total as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} [{elapsed_precise} < {eta_precise}] {msg}",
        ) {
            bar.set_style(style);
        }
        bar.set_position(first as u64);
        self.bar = Some(bar);
    }

    fn step(&mut self, r: &StepReport) {
        let m = self.mean.map_or(r.loss, |m| 0.95 * m + 0.05 * r.loss);
        self.mean = Some(m);
        if let Some(bar) = &self.bar {
            bar.set_position(r.step as u64);
            bar.set_message(format!(
                "loss {:.4} (avg {m:.4}) lr {:.2e} |g| {:.3} {:.2} s/step",
                r.loss, r.lr, r.grad_norm, r.seconds
            ));
        }
    }

    fn checkpoint(&mut self, step: usize, dir: &std::path::Path) {
        if let Some(bar) = &self.bar {
            bar.println(format!("step {step}: checkpoint {}", dir.display()));
        }
    }

    fn finish(&mut self) {
        if let Some(bar) = &self.bar {
            bar.finish();
        }
    }
}
