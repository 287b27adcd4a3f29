//! Project automation for pebble-contact, as a library so the integration tests can drive it.
//!
//! * [`sweep`]: `cargo xtask sweep`, the paper's whole pipeline over a grid (see `docs/sweep.md`).
//! * [`bench`]: `cargo xtask bench`, the engine and model benchmarks into `docs/performance.md`.

pub mod bench;
pub mod bench_lammps;
mod stats;
pub mod sweep;
