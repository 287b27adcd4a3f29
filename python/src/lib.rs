//! # pebble-contact-python
//!
//! The Python module `pebble_contact` (docs/python.md): the contact model, the comet 67P
//! inversion, materials and readers of the project's files, for notebooks. The PyO3 layer
//! (`py/`, feature `python`, built by maturin) is thin: it converts arguments and results and
//! calls the library crates; the file readers below are plain Rust so that `cargo test` covers
//! them without a Python interpreter.

mod error;
mod folders;
mod table;

pub use error::ReadError;
pub use folders::{read_json, CollisionRun, SweepResults};
pub use table::{Column, Table};

#[cfg(feature = "python")]
mod py;
