//! # comet67p
//!
//! (filled in by its issue)
