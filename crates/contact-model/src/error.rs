//! The crate's error type: every failure names the offending value and its allowed range.

use crate::saturation::SaturationKind;

/// Everything that can go wrong in the contact model, its fits and its I/O.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// An input outside its allowed range (NaN and infinities included).
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// The parameter, with its unit (as on the command line / in the data file).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// Human-readable allowed range.
        allowed: String,
    },
    /// a/r_p lies where phi_e would exceed phi_max (paper Eq. 6 leaves the physical domain).
    #[error(
        "a_over_rp = {a_over_rp} is beyond the model's domain for phi_s = {phi_s}: phi_e reaches \
         phi_max = sqrt(2) pi / 6 at a_over_rp = {a_over_rp_max}; allowed (0, {a_over_rp_max})"
    )]
    BeyondClosePacking {
        /// The requested a/r_p.
        a_over_rp: f64,
        /// The initial filling factor of the model.
        phi_s: f64,
        /// Where phi_e reaches phi_max.
        a_over_rp_max: f64,
    },
    /// The requested v0 is beyond the largest reachable velocity (strict inverse only).
    #[error(
        "v0_cm_s = {v0_cm_s} exceeds the largest reachable v0 = {v0_max_cm_s} cm/s \
         ({kind} at a_over_rp = {a_over_rp_max}); allowed (0, {v0_max_cm_s}]"
    )]
    Saturated {
        /// The requested velocity.
        v0_cm_s: f64,
        /// The largest velocity the model reaches.
        v0_max_cm_s: f64,
        /// a/r_p at that velocity.
        a_over_rp_max: f64,
        /// Why the model stops there.
        kind: SaturationKind,
    },
    /// Model 2 starts with phi_e(a -> 0) = phi_s (1 + pi/C_2), which must stay below phi_max.
    #[error(
        "model 2 has no solution for phi_s = {phi_s} with C_2 = {c2}: phi_e(a -> 0) = \
         phi_s (1 + pi/C_2) >= phi_max; allowed phi_s < {phi_s_max}"
    )]
    Model2NoSolution {
        /// The initial filling factor.
        phi_s: f64,
        /// The model-2 constant.
        c2: f64,
        /// The largest admissible phi_s for this C_2.
        phi_s_max: f64,
    },
    /// An iterative solve stopped without meeting its tolerance.
    #[error("{what} did not converge: {detail}")]
    NoConvergence {
        /// Which solve.
        what: &'static str,
        /// Iterations, residuals, termination reason.
        detail: String,
    },
    /// A fit whose minimum lies on (or within tolerance of) the edge of its bracket.
    #[error(
        "fit of {what}: the minimum of sigma^2 lies at the bracket edge ({best} in [{lo}, {hi}]); \
         widen the bracket (--c-min/--c-max)"
    )]
    MinimumAtEdge {
        /// The fitted constant's name.
        what: &'static str,
        /// Where the minimiser ended.
        best: f64,
        /// Bracket low end.
        lo: f64,
        /// Bracket high end.
        hi: f64,
    },
    /// Too few usable data points.
    #[error(
        "fit of {what} needs at least {needed} usable data points, got {got}{}",
        crate::skip::in_parentheses(.skipped)
    )]
    TooFewPoints {
        /// The fitted constant's name.
        what: &'static str,
        /// Usable points (after selection and skipping).
        got: usize,
        /// Points needed.
        needed: usize,
        /// Why the other points were skipped, per reason.
        skipped: crate::skip::SkipCounts,
    },
    /// A malformed or unreadable data file.
    #[error("data file {path}: {detail}")]
    Data {
        /// The file.
        path: String,
        /// What is wrong (row, column, value).
        detail: String,
    },
    /// A material that cannot be built or loaded.
    #[error(transparent)]
    Material(#[from] jkr_contact::MaterialError),
    /// An error from argmin.
    #[error(transparent)]
    Optim(#[from] argmin::core::Error),
    /// File output failed.
    #[error("cannot write {path}: {detail}")]
    Output {
        /// The file.
        path: String,
        /// The I/O or drawing error.
        detail: String,
    },
}

/// A failed atomic write is an output error on that file.
impl From<jkr_contact::io::WriteError> for ModelError {
    fn from(e: jkr_contact::io::WriteError) -> Self {
        let jkr_contact::io::WriteError::Io { path, source } = e;
        Self::Output {
            path: path.display().to_string(),
            detail: source.to_string(),
        }
    }
}

/// `Ok(x)` when `x` is finite and `lo < x < hi` (open interval), else `OutOfRange`.
pub(crate) fn check_open(name: &'static str, x: f64, lo: f64, hi: f64) -> Result<f64, ModelError> {
    if x.is_finite() && x > lo && x < hi {
        Ok(x)
    } else {
        Err(ModelError::OutOfRange {
            name,
            value: x,
            allowed: format!("finite, in ({lo}, {hi})"),
        })
    }
}

/// `Ok(x)` when `x` is finite and `> 0`, else `OutOfRange`.
pub(crate) fn check_positive(name: &'static str, x: f64) -> Result<f64, ModelError> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(ModelError::OutOfRange {
            name,
            value: x,
            allowed: "finite and > 0".into(),
        })
    }
}
