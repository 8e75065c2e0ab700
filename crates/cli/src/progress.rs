//! The terminal's progress displays: the libraries report through `model::progress`'s observers
//! and `sim::Progress`, and these draw them.

use indicatif::{ProgressBar, ProgressStyle};
use model::trainer::StepReport;
use std::sync::Mutex;

/// Training: a bar with the step, the loss (and its running mean), learning rate, s/step and ETA.
#[derive(Debug, Default)]
pub struct TrainBar {
    bar: Option<ProgressBar>,
    mean: Option<f64>,
}

impl TrainBar {
    /// A fresh bar, boxed for the experiment runner.
    pub fn boxed() -> Box<dyn model::progress::TrainObserver> {
        Box::new(TrainBar::default())
    }
}

impl model::progress::TrainObserver for TrainBar {
    fn start(&mut self, first: usize, total: usize) {
        let bar = ProgressBar::new(total as u64);
        if let Ok(style) = ProgressStyle::with_template(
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
            let clean = r.clean.map_or_else(String::new, |c| {
                format!(" x0 depth {:.1} mm", 1e3 * c.penetration)
            });
            bar.set_message(format!(
                "loss {:.4} (avg {m:.4}) lr {:.2e} |g| {:.3} {:.2} s/step{clean}",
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

/// A job counted in `unit`s: a bar with elapsed time and ETA, or, without a terminal bar, the
/// job's log lines on stderr.
pub struct CountBar {
    bar: Mutex<ProgressBar>,
    unit: &'static str,
    /// Clear the bar when the job ends (a step of a larger run) instead of leaving it drawn.
    clear: bool,
    /// No bar: log lines instead.
    lines: bool,
}

impl CountBar {
    fn with(unit: &'static str, clear: bool, lines: bool) -> Self {
        CountBar {
            bar: Mutex::new(ProgressBar::hidden()),
            unit,
            clear,
            lines,
        }
    }

    /// A bar over `unit`s (`"grasps"`, `"objects"`).
    pub fn new(unit: &'static str) -> Self {
        CountBar::with(unit, false, false)
    }

    /// A bar that disappears when its job ends.
    pub fn transient(unit: &'static str) -> Self {
        CountBar::with(unit, true, false)
    }

    /// No bar: the job's log lines on stderr instead.
    pub fn lines(unit: &'static str) -> Self {
        CountBar::with(unit, false, true)
    }

    fn with_bar(&self, f: impl FnOnce(&mut ProgressBar)) {
        if let Ok(mut bar) = self.bar.lock() {
            f(&mut bar);
        }
    }
}

impl sim::Progress for CountBar {
    fn start(&self, total: usize, done: usize) {
        if self.lines {
            return;
        }
        let bar = ProgressBar::new(total as u64);
        let template = format!(
            "{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {}, eta {{eta}} {{msg}}",
            self.unit
        );
        if let Ok(style) = ProgressStyle::with_template(&template) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_position(done as u64);
        self.with_bar(|b| *b = bar);
    }

    fn update(&self, done: usize, message: &str) {
        self.with_bar(|b| {
            b.set_position(done as u64);
            b.set_message(message.to_string());
        });
    }

    fn note(&self, line: &str) {
        if self.lines {
            eprintln!("{line}");
        } else {
            self.with_bar(|b| b.println(line));
        }
    }

    fn log(&self, line: &str) {
        if self.lines {
            eprintln!("{line}");
        }
    }

    fn finish(&self) {
        self.with_bar(|b| {
            if self.clear {
                b.finish_and_clear();
            } else {
                b.finish();
            }
        });
    }
}

/// Sampling, batch by batch: the same bar, counted in grasps.
impl model::progress::SampleProgress for CountBar {
    fn start(&self, total: usize) {
        sim::Progress::start(self, total, 0);
    }

    fn sampled(&self, done: usize) {
        sim::Progress::update(self, done, "");
    }

    fn finish(&self) {
        sim::Progress::finish(self);
    }
}
