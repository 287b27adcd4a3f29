//! Points a fit cannot use and why (issue 18 §1): a fit skips them, counts them per reason and
//! never stops on one of them (docs/contact-model.md §7).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::data::FitPoint;
use crate::model::PHI_MAX;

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

/// Why model 1 or 2 cannot describe `p` at all (before any constant is chosen), if it cannot.
/// `n_con_norm` is checked only where `with_n_con` (the C_con fit).
pub(crate) fn point_reason(p: &FitPoint, with_n_con: bool) -> Option<SkipReason> {
    let values = [p.phi_s, p.v0_cm_s, p.a_over_rp];
    if values.iter().any(|v| !v.is_finite()) || (with_n_con && !p.n_con_norm.is_finite()) {
        return Some(SkipReason::NonFinite);
    }
    if !(p.phi_s > 0.0 && p.phi_s < PHI_MAX && p.v0_cm_s > 0.0)
        || (with_n_con && p.n_con_norm < 0.0)
    {
        return Some(SkipReason::OutOfRange);
    }
    if p.a_over_rp <= 0.0 {
        return Some(SkipReason::NoContact);
    }
    if p.a_over_rp >= 1.0 {
        return Some(SkipReason::AOverRpAtLeast1);
    }
    if with_n_con && p.n_con_norm == 0.0 {
        return Some(SkipReason::NoContactPoints);
    }
    None
}
