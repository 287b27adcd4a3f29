//! Project automation for pebble-contact, as a library so the integration tests can drive it.
//!
//! * [`sweep`]: `cargo xtask sweep`, the paper's whole pipeline over a grid (see `docs/sweep.md`).
//! * [`bench`]: `cargo xtask bench`, the engine and model benchmarks into `docs/performance.md`,
//!   and the comparisons with LAMMPS (`bench vs-lammps`, `bench scaling`).
//! * [`slurm_check`]: `cargo xtask slurm-check`, the sweep's Slurm scripts on a real
//!   single-node Slurm.
//! * [`test_all`]: `cargo xtask test`, the README's test command (tools, workspace tests,
//!   Python tests, Slurm check).
//! * [`python_test`]: `cargo xtask python-test`, the Python wheel built, installed and tested.

pub mod bench;
pub mod python_test;
pub mod slurm_check;
pub mod sweep;
pub mod test_all;
