//! The sweep configuration: the TOML file a preset or a user provides, its validation, and the
//! hash that ties a results folder to the configuration that produced it.
//!
//! Every key carries its unit in its name (`v0_cm_s`, `dt_over_tc`). Keys that are checked for
//! range after parsing are read as `toml::Spanned` so that a bad value is reported with its line,
//! not only its name.
//!
//! One job per module: `source` (presets and files), `raw` (the TOML schema as written),
//! `parse` (parsing and validation), `schema` (the validated config and its hash), `error`.

mod error;
mod parse;
mod raw;
mod schema;
mod source;
#[cfg(test)]
mod tests;

pub use error::ConfigError;
pub use parse::PHI_MAX;
pub use schema::{fnv1a64, CollisionConfig, FitConfig, MaterialGrid, PebbleConfig, SweepConfig};
pub use source::{ConfigSource, PRESETS};
