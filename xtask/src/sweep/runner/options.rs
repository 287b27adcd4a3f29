//! What a sweep invocation is given (its options) and how it ends (its outcome or error).

use std::path::PathBuf;

use super::super::config::ConfigError;
use super::super::grid::Shard;
use super::super::report::ReportSummary;
use super::super::stages::StageError;
use super::super::store::StoreError;

/// Sweep failures (each prints as one clear sentence).
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// Bad config.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Results folder problem.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A pipeline stage failed while preparing a pebble.
    #[error("preparing pebble {id}: {source}")]
    Prepare {
        /// Unit id.
        id: String,
        /// Why.
        source: StageError,
    },
    /// Some collisions failed (the others are saved; rerun to retry the failed ones).
    #[error("{failed} of {total} points failed (finished points are saved; rerun to retry); first: {first}")]
    Points {
        /// Failed count.
        failed: usize,
        /// Attempted count.
        total: usize,
        /// First error.
        first: String,
    },
    /// Report stage failed.
    #[error("report: {0}")]
    Report(String),
    /// The estimated cost needs confirmation.
    #[error(
        "{0}\nrerun with --yes to start it (or use --shard / --emit-slurm to run it on a cluster)"
    )]
    NeedsYes(String),
    /// `--merge` before every shard finished.
    #[error("cannot merge {dir}: {missing} of {total} points have no result yet (first missing: {first}); run the missing shards first")]
    Incomplete {
        /// Results folder.
        dir: PathBuf,
        /// Missing count.
        missing: usize,
        /// Grid size.
        total: usize,
        /// A missing point id.
        first: String,
    },
    /// `--merge` found a point whose stored files do not verify.
    #[error("cannot merge {dir}: point {id}: stored files do not verify ({reason}); rerun its shard to redo it")]
    Unverified {
        /// Results folder.
        dir: PathBuf,
        /// The point.
        id: String,
        /// What failed.
        reason: String,
    },
    /// Thread pool setup.
    #[error("--threads: {0}")]
    Threads(String),
    /// Log file.
    #[error("cannot open the sweep log: {0}")]
    Log(std::io::Error),
}

/// How a sweep is run (command-line options; none of them changes the numbers).
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Results folder.
    pub out: PathBuf,
    /// The slice of the grid to run.
    pub shard: Shard,
    /// Move an incompatible results folder aside and start fresh.
    pub force: bool,
    /// Confirm an expensive sweep.
    pub yes: bool,
    /// Worker threads (`None`: rayon's default, one per core).
    pub threads: Option<usize>,
    /// No stderr output (the log file is still written).
    pub quiet: bool,
    /// Only prepare pebbles (the first Slurm stage).
    pub prepare_only: bool,
}

/// How a sweep invocation ended.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// All done already; nothing was run.
    NothingToDo {
        /// Grid points.
        points: usize,
    },
    /// A shard finished; `--merge` makes the report.
    ShardDone {
        /// Points run now.
        ran: usize,
    },
    /// Pebbles prepared (`--prepare-only`).
    Prepared {
        /// Units prepared.
        units: usize,
    },
    /// The report was (re)built.
    Report(ReportSummary),
}
