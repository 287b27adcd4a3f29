//! The pipeline stages, and the only place where the sweep calls the physics crates.
//!
//! The runner and the report see the [`Stages`] trait and the plain data types below; the
//! implementation for the real crates is [`CrateStages`]. Wiring a crate's API in, or following
//! a change of it, is a change to `stages/crates.rs` only.

mod crates;
mod interval;
mod pipeline;
mod types;

pub use crates::{CrateStages, AGGREGATE_FILE};
pub use pipeline::Stages;
pub use types::{
    CollisionMeasure, CollisionOutput, ConnectionSample, FitDatum, FitInterval, FitKind,
    FitOutcome, ModelPoint, PebbleInfo, StageError,
};
