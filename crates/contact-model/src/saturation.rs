//! Why the model's domain ends (`docs/contact-model.md`): shared by the model (`model.rs`) and
//! its error type (`error.rs`), so neither has to import the other.

use serde::{Deserialize, Serialize};

/// Why the inverse a/r_p(v0) cannot go beyond a certain v0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SaturationKind {
    /// a reaches r_p while phi_e < phi_max: v0(a/r_p = 1) is finite and is the maximum.
    PebbleRadius,
    /// phi_e reaches phi_max at some a/r_p < 1, where v0 diverges. The maximum is then v0 at the
    /// largest double a/r_p with phi_e < phi_max (huge, but finite).
    ClosePacking,
}

impl std::fmt::Display for SaturationKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SaturationKind::PebbleRadius => "a reaches r_p",
            SaturationKind::ClosePacking => "phi_e reaches phi_max",
        })
    }
}
