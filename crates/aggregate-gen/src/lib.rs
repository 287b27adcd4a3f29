//! # aggregate-gen
//!
//! The initial pebbles of the paper (Tatsuuma et al. 2025, its Section 2.2 and Fig. 1):
//! ballistic cluster-cluster aggregates (BCCA), their compression in a periodic box, the carved
//! spherical pebble and the eight-cell merge, plus the aggregate file format every other crate
//! reads. CGS units throughout; physics references are to `shared/docs/physics.md`.

mod contact;
mod error;
mod format;
mod io;

pub use contact::ContactRecord;
pub use error::{AggregateError, Result};
pub use format::{code_version, Aggregate, GrowthLevel, Provenance, FORMAT_VERSION};
