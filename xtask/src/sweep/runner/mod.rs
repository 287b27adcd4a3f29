//! Runs the grid: prepares the pebbles, runs the collisions in parallel, and publishes every
//! unit atomically so a killed sweep resumes where it stopped.
//!
//! One job per module: `options` (what a run is given and returns), `pool` (the worker pool),
//! `context` (the invocation's shared state and unit ids), `needs` (which units are missing),
//! `prepare` and `collide` (the two stages), `sweep` (one invocation), `merge` (`--merge`).

mod collide;
mod context;
mod merge;
mod needs;
mod options;
mod pool;
mod prepare;
mod sweep;
#[cfg(test)]
mod tests;

pub use merge::run_merge;
pub use options::{Outcome, RunOptions, SweepError};
pub use pool::with_threads;
pub use sweep::run_sweep;
