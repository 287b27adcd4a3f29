//! The one error type of the crate.

use std::path::PathBuf;

/// Everything that can go wrong while setting up, running or writing a collision.
#[derive(Debug, thiserror::Error)]
pub enum CollisionError {
    /// A parameter outside its allowed range.
    #[error("{name} = {value} is out of range: {allowed}")]
    BadParameter {
        /// Parameter name with unit.
        name: &'static str,
        /// The offending value, printed.
        value: String,
        /// The allowed range, in words, limits as numbers.
        allowed: String,
    },
    /// A parameter or speed beyond its physically derived limit (docs/physics.md §2.1).
    #[error(transparent)]
    Limit(#[from] jkr_contact::limits::LimitError),
    /// The input pebble cannot be used (not one body, periodic contacts, invalid file content).
    #[error("bad pebble {0}")]
    BadPebble(String),
    /// The two pebbles are made of different materials.
    #[error(
        "the two pebbles have different materials ('{a}' and '{b}'); collisions need one material"
    )]
    MaterialMismatch {
        /// Material of pebble A.
        a: String,
        /// Material of pebble B.
        b: String,
    },
    /// Reading the pebble file failed.
    #[error(transparent)]
    Aggregate(#[from] aggregate_gen::AggregateError),
    /// The material is invalid.
    #[error(transparent)]
    Material(#[from] jkr_contact::MaterialError),
    /// The engine refused the state or failed.
    #[error("engine: {0}")]
    Engine(String),
    /// The state became non-finite (time step too large?).
    #[error("the simulation blew up at step {step}: {what} is not finite (time step too large?)")]
    NonFinite {
        /// Step at which it was noticed.
        step: u64,
        /// What became non-finite.
        what: &'static str,
    },
    /// A run guard failed (crate::guards); the outputs were written, marked `valid: false`.
    #[error("the run is not valid: {reason}; its files are kept in {} (summary.json: \"valid\": false)", dir.display())]
    Invalid {
        /// The run's folder.
        dir: PathBuf,
        /// Why.
        reason: String,
    },
    /// The output folder already holds a finished run.
    #[error("{0} already holds a finished run (summary.json); use --force to overwrite")]
    Finished(PathBuf),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// A checkpoint signal stopped the run after its checkpoint was written; the same command
    /// resumes it (docs/collisions.md "Checkpoints and resume").
    #[error("stopped by {signal} at step {step}; checkpoint written to {path}: run the same command again to resume")]
    Interrupted {
        /// The signal's name.
        signal: String,
        /// Its number (the exit status is 128 + it).
        signal_number: i32,
        /// The step the checkpoint holds.
        step: u64,
        /// The checkpoint file.
        path: PathBuf,
    },
    /// A bad checkpoint interval or a signal handler that could not be installed.
    #[error(transparent)]
    Checkpoint(#[from] jkr_contact::checkpoint::CheckpointError),
    /// A checkpoint cannot be used to resume this command.
    #[error("{path}: cannot resume: {reason}")]
    Resume {
        /// The checkpoint file.
        path: PathBuf,
        /// What differs or is wrong, naming the value.
        reason: String,
    },
    /// The figure could not be drawn.
    #[error("{path}: cannot draw the figure: {reason}")]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
}

/// A failed atomic write is an I/O error on that file.
impl From<jkr_contact::io::WriteError> for CollisionError {
    fn from(e: jkr_contact::io::WriteError) -> Self {
        let jkr_contact::io::WriteError::Io { path, source } = e;
        Self::Io { path, source }
    }
}

impl CollisionError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}

/// Result alias of the crate.
pub type Result<T, E = CollisionError> = std::result::Result<T, E>;
