//! The check's error type and its log lines (seconds since the start, on stdout).

use std::sync::OnceLock;
use std::time::Instant;

/// Why the check failed (one sentence each).
#[derive(Debug, thiserror::Error)]
pub enum CheckError {
    /// A step of the check failed.
    #[error("slurm-check: {0}")]
    Step(String),
}

/// When the check started (fixed by the first call).
pub(crate) fn started() -> Instant {
    static T: OnceLock<Instant> = OnceLock::new();
    *T.get_or_init(Instant::now)
}

/// A log line with the seconds since the check started.
pub(crate) fn log(msg: &str) {
    println!(
        "[slurm-check {:>6.1}s] {msg}",
        started().elapsed().as_secs_f64()
    );
}
