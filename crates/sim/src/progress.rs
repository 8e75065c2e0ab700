//! Progress of long jobs counted in units (grasps, objects). Library code reports through this
//! trait and never prints; the binary draws a bar or writes log lines, a script passes [`Quiet`].

/// Receives the progress of a job.
pub trait Progress: Sync {
    /// The job has `total` units, `done` of them finished by an earlier run.
    fn start(&self, _total: usize, _done: usize) {}
    /// `done` units are finished; `message` names what is being worked on.
    fn update(&self, _done: usize, _message: &str) {}
    /// A line every user should see (an object left out, say).
    fn note(&self, _line: &str) {}
    /// A detail for logs: what a bar already shows, in words.
    fn log(&self, _line: &str) {}
    /// The job ended.
    fn finish(&self) {}
}

/// Reports nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct Quiet;

impl Progress for Quiet {}
