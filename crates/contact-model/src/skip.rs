//! Points a fit cannot use and why (issue 18 §1): a fit skips them, counts them per reason and
//! never stops on one of them (docs/contact-model.md §7).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// Why a data point was left out of a fit; the JSON keys of `skipped` (snake case).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SkipReason {
    /// The data file's `valid` column says false (the sweep marks failed or suspect runs).
    FlaggedInvalid,
    /// A value is NaN or infinite.
    NonFinite,
    /// A value outside its range (phi_s in (0, phi_max), v0 > 0, n_con >= 0, r_p, r0 > 0).
    OutOfRange,
    /// a/r_p <= 0: no contact surface.
    NoContact,
    /// a/r_p >= 1: the contact surface is as wide as the pebble (saturated; Eq. 4 ends there).
    #[serde(rename = "a_over_rp_at_least_1")]
    AOverRpAtLeast1,
    /// The model saturates before this a/r_p (phi_e reaches phi_max) for every constant of the
    /// fit's bracket (or, for C_con, at the C used for phi_e).
    Saturated,
    /// N_con = 0 (the C_con fit takes its logarithm).
    NoContactPoints,
}

impl SkipReason {
    /// The JSON key (as serialised).
    pub fn key(self) -> &'static str {
        match self {
            SkipReason::FlaggedInvalid => "flagged_invalid",
            SkipReason::NonFinite => "non_finite",
            SkipReason::OutOfRange => "out_of_range",
            SkipReason::NoContact => "no_contact",
            SkipReason::AOverRpAtLeast1 => "a_over_rp_at_least_1",
            SkipReason::Saturated => "saturated",
            SkipReason::NoContactPoints => "no_contact_points",
        }
    }
}

/// Skipped points per reason.
pub type SkipCounts = BTreeMap<SkipReason, usize>;

/// Adds `other`'s counts to `into`.
pub fn merge_counts(into: &mut SkipCounts, other: &SkipCounts) {
    for (k, n) in other {
        *into.entry(*k).or_insert(0) += n;
    }
}

/// "2 a_over_rp_at_least_1, 1 non_finite" (empty string when nothing was skipped).
pub fn describe(counts: &SkipCounts) -> String {
    counts
        .iter()
        .map(|(k, n)| format!("{n} {}", k.key()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// " (skipped: 2 a_over_rp_at_least_1)", or "" when nothing was skipped (error messages).
pub(crate) fn in_parentheses(counts: &SkipCounts) -> String {
    if counts.is_empty() {
        String::new()
    } else {
        format!(" (skipped: {})", describe(counts))
    }
}
