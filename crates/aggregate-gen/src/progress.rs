//! Progress reporting for long steps, decoupled from how it is shown (indicatif bar on a
//! terminal, plain log lines otherwise; see main.rs).

/// Receives progress of a long-running step.
pub trait Progress {
    /// A new phase with `total` units of work (0 when unknown).
    fn start(&mut self, phase: &str, total: u64);
    /// `done` units of the current phase are complete; `status` is a short state line.
    fn update(&mut self, done: u64, status: &str);
    /// The current phase is complete.
    fn finish(&mut self, summary: &str);
}

/// Discards all progress (library default, tests).
#[derive(Debug, Default, Clone, Copy)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&mut self, _phase: &str, _total: u64) {}
    fn update(&mut self, _done: u64, _status: &str) {}
    fn finish(&mut self, _summary: &str) {}
}
