//! # aggregate-gen
//!
//! (filled in by its issue)
