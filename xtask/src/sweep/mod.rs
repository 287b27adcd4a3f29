//! `cargo xtask sweep`: the paper's pipeline over a grid, resumable, shardable, with a report.
//!
//! One job per module: `config` (the TOML file), `grid` (points, ids, seeds, shards), `stages`
//! (the only module that calls the physics crates), `store` (results folder, atomic
//! publication; `files` its error type and file primitives), `integrity` (checksums of stored
//! folders), `lock` (one run per folder and shard), `records` (the stored results and their
//! loaders), `runner` (the run itself), `cost` (estimates), `progress` (bar and log), `report`
//! (the output; `plot` draws its SVGs), `slurm` (cluster scripts).

pub mod config;
pub mod cost;
pub mod files;
pub mod grid;
pub mod integrity;
pub mod lock;
mod plot;
mod png;
pub mod progress;
pub mod records;
pub mod report;
pub mod runner;
pub mod slurm;
pub mod stages;
pub mod store;
