//! Fits of the model constants to simulation data (paper Appendix C and Appendix A):
//!
//! * sigma^2(C) = sum [log10 v0_data - log10 v0(a_data/r_p,data; C)]^2 (Eq. C1), model 1;
//! * the same with model 2's v0 (Eq. A4) for C_2;
//! * sigma_con^2(C_con) = sum [log10 N_con,data (r_p/r0)^-2 - log10 C_con phi_e (a/r_p)^2]^2
//!   (Eq. C2), whose minimiser has the closed form log C_con = mean of the residuals, used as a
//!   cross-check of the numerical minimiser.
//!
//! Each fit scans sigma^2 on a log-spaced grid (the curve the paper plots in Figs. 7, 8, 10),
//! then refines the grid minimum with argmin's `BrentOpt` in t = ln C (dimensionless and O(1), so
//! the absolute tolerance is meaningful), and refuses a minimum at the bracket edge or a solve that
//! stopped for any reason other than convergence.

use std::f64::consts::LN_10;

use argmin::core::{CostFunction, Executor, State, TerminationReason};
use argmin::solver::brent::BrentOpt;
use serde::{Deserialize, Serialize};

use crate::data::FitPoint;
use crate::error::{check_positive, ModelError};
use crate::model::{
    bracket_terms, compressed_volume_log, s_of, shape_eps_and_log_derivative, ContactModel, Model,
    C_DEFAULT,
};
use crate::skip::{merge_counts, SkipCounts, SkipReason};

/// Which constant a fit determines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FitTarget {
    /// C of model 1 (Eq. C1).
    C,
    /// C_con of Eq. 15 (Eq. C2).
    CCon,
    /// C_2 of model 2 (Appendix A with Eq. C1).
    C2,
}

impl FitTarget {
    /// Name used in messages.
    pub fn name(self) -> &'static str {
        match self {
            FitTarget::C => "C",
            FitTarget::CCon => "C_con",
            FitTarget::C2 => "C_2",
        }
    }
}

/// Bracket, grid and fixed constants of a fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Low end of the bracket (> 0).
    pub c_min: f64,
    /// High end of the bracket (> c_min).
    pub c_max: f64,
    /// Number of log-spaced grid points of the sigma^2 curve (>= 3).
    pub curve_points: usize,
    /// C of model 1 used for phi_e in the C_con fit.
    pub c_for_phi_e: f64,
}

impl FitOptions {
    /// Defaults: C in [0.1, 20], C_2 in [0.5, 100], C_con in [1e-3, 1e3]; 200 grid points.
    pub fn default_for(target: FitTarget) -> Self {
        let (c_min, c_max) = match target {
            FitTarget::C => (0.1, 20.0),
            FitTarget::C2 => (0.5, 100.0),
            FitTarget::CCon => (1e-3, 1e3),
        };
        Self {
            c_min,
            c_max,
            curve_points: 200,
            c_for_phi_e: C_DEFAULT,
        }
    }

    fn validate(&self) -> Result<(), ModelError> {
        check_positive("c_min", self.c_min)?;
        check_positive("c_max", self.c_max)?;
        if self.c_max <= self.c_min {
            return Err(ModelError::OutOfRange {
                name: "c_max",
                value: self.c_max,
                allowed: format!("> c_min = {}", self.c_min),
            });
        }
        if !(3..=crate::MAX_CURVE_POINTS).contains(&self.curve_points) {
            return Err(ModelError::OutOfRange {
                name: "points",
                value: self.curve_points as f64,
                allowed: format!("in [3, {}]", crate::MAX_CURVE_POINTS),
            });
        }
        check_positive("c_for_phi_e", self.c_for_phi_e)?;
        Ok(())
    }
}

/// The outcome of a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitResult {
    /// The fitted constant.
    pub what: FitTarget,
    /// Best-fit value.
    pub best: f64,
    /// sigma^2 (or sigma_con^2) at the best fit.
    pub sigma2_min: f64,
    /// The scanned curve, [constant, sigma^2] pairs (only where the model covers every point).
    pub curve: Vec<[f64; 2]>,
    /// Data points used (the same as `n_used`; kept for older readers).
    pub n_points: usize,
    /// Data points used.
    pub n_used: usize,
    /// Data points skipped, all reasons together (the sum of `skipped`).
    pub n_skipped: usize,
    /// Skipped points per reason ([`SkipReason`]'s snake-case keys).
    pub skipped: SkipCounts,
    /// BrentOpt iterations.
    pub iterations: u64,
    /// Closed-form minimiser (C_con fit only).
    pub closed_form_best: Option<f64>,
    /// Below this C every data point cannot be reached (phi_e >= phi_max): sigma^2 = inf there.
    pub c_min_feasible: Option<f64>,
}

/// One data point of a compression-constant fit, with everything independent of C precomputed.
#[derive(Debug, Clone, Copy)]
struct PreparedPoint {
    ln_v0_data: f64,
    /// g(x) with eps = g/C (stable form; model dependent).
    shape: f64,
    /// ln W(x) (x^3 or x^2 delta/r_p).
    ln_w: f64,
    phi_s: f64,
    dphi_max: f64,
    w_s: f64,
    ln_two_e_over_m0: f64,
}

/// sigma^2 of Eq. C1 as a function of the compression constant, prepared for fast evaluation
/// (about 30 ns per data point and C).
#[derive(Debug, Clone)]
pub struct Sigma2Curve {
    model: Model,
    points: Vec<PreparedPoint>,
    c_min_feasible: f64,
    skipped: SkipCounts,
}

impl Sigma2Curve {
    /// Prepares sigma^2(C) (model 1) or sigma^2(C_2) (model 2) over `points`, skipping the
    /// points the model cannot describe ([`SkipReason`]). Errors: fewer than two usable points.
    pub fn new(points: &[FitPoint], model: Model) -> Result<Self, ModelError> {
        Self::within(points, model, f64::INFINITY)
    }

    /// As [`Sigma2Curve::new`], also skipping (as `saturated`) points that need a constant above
    /// `c_max` to stay below phi_max, so that one such point cannot empty the whole bracket.
    pub fn within(points: &[FitPoint], model: Model, c_max: f64) -> Result<Self, ModelError> {
        let what = match model {
            Model::One => FitTarget::C,
            Model::Two => FitTarget::C2,
        };
        let mut prepared = Vec::with_capacity(points.len());
        let mut skipped = SkipCounts::new();
        let mut c_min_feasible: f64 = 0.0;
        for p in points {
            if let Some(reason) = point_reason(p, false) {
                *skipped.entry(reason).or_insert(0) += 1;
                continue;
            }
            let base = ContactModel::new(&p.material, p.phi_s)?;
            let (phi_s, dphi_max, w_s, two_e_over_m0) = base.eq14_constants();
            let x = p.a_over_rp;
            let s = s_of(x);
            let shape = shape_eps_and_log_derivative(model, x, s).0;
            // phi_e < phi_max <=> phi_max - phi_s - phi_s g/C > 0 <=> C > phi_s g/(phi_max - phi_s).
            let c_needed = phi_s * shape / dphi_max;
            if c_needed >= c_max || c_needed.is_nan() {
                *skipped.entry(SkipReason::Saturated).or_insert(0) += 1;
                continue;
            }
            c_min_feasible = c_min_feasible.max(c_needed);
            prepared.push(PreparedPoint {
                ln_v0_data: p.v0_cm_s.ln(),
                shape,
                ln_w: compressed_volume_log(model, x, s).0,
                phi_s,
                dphi_max,
                w_s,
                ln_two_e_over_m0: two_e_over_m0.ln(),
            });
        }
        if prepared.len() < 2 {
            return Err(too_few(what, prepared.len(), &skipped));
        }
        Ok(Self {
            model,
            points: prepared,
            c_min_feasible,
            skipped,
        })
    }

    /// Points the curve left out, per reason.
    pub fn skipped(&self) -> &SkipCounts {
        &self.skipped
    }

    /// Points the curve uses.
    pub fn n_used(&self) -> usize {
        self.points.len()
    }

    /// The model whose constant this curve scans.
    pub fn model(&self) -> Model {
        self.model
    }

    /// Below (or at) this constant some data point lies beyond phi_max and sigma^2 is infinite.
    pub fn c_min_feasible(&self) -> f64 {
        self.c_min_feasible
    }

    /// sigma^2 at `c` (paper Eq. C1), or `None` where some point is beyond the model's domain.
    pub fn sigma2(&self, c: f64) -> Option<f64> {
        if !(c.is_finite() && c > self.c_min_feasible) {
            return None;
        }
        let ln_c = c.ln();
        let mut sum = 0.0;
        for p in &self.points {
            let eps = p.shape / c;
            if !(p.dphi_max - p.phi_s * eps > 0.0 && p.phi_s * (1.0 + eps) < crate::model::PHI_MAX)
            {
                return None;
            }
            let (_, _, ln_d) = bracket_terms(p.phi_s, p.dphi_max, p.w_s, eps);
            // paper Eq. 14 (or A4) in log form.
            let ln_v0 = 0.5 * (p.ln_two_e_over_m0 + ln_c + eps.ln_1p() + p.ln_w + ln_d);
            let r = (p.ln_v0_data - ln_v0) / LN_10;
            sum += r * r;
        }
        Some(sum)
    }

    /// sigma^2 on `n` log-spaced constants in [lo, hi], skipping infeasible ones.
    pub fn scan(&self, lo: f64, hi: f64, n: usize) -> Vec<[f64; 2]> {
        log_grid(lo, hi, n)
            .into_iter()
            .filter_map(|c| self.sigma2(c).map(|s| [c, s]))
            .collect()
    }
}

fn too_few(what: FitTarget, got: usize, skipped: &SkipCounts) -> ModelError {
    ModelError::TooFewPoints {
        what: what.name(),
        got,
        needed: 2,
        skipped: skipped.clone(),
    }
}

impl FitResult {
    /// Adds points skipped before the fit (while reading the data file) to the counts.
    pub fn add_skipped(&mut self, more: &SkipCounts) {
        merge_counts(&mut self.skipped, more);
        self.n_skipped = self.skipped.values().sum();
    }
}

/// Why model 1 or 2 cannot describe `p` at all (before any constant is chosen), if it cannot.
/// `n_con_norm` is checked only where `with_n_con` (the C_con fit).
pub(crate) fn point_reason(p: &FitPoint, with_n_con: bool) -> Option<SkipReason> {
    let values = [p.phi_s, p.v0_cm_s, p.a_over_rp];
    if values.iter().any(|v| !v.is_finite()) || (with_n_con && !p.n_con_norm.is_finite()) {
        return Some(SkipReason::NonFinite);
    }
    if !(p.phi_s > 0.0 && p.phi_s < crate::model::PHI_MAX && p.v0_cm_s > 0.0)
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

/// `n` log-spaced values from `lo` to `hi` inclusive (n >= 2, 0 < lo < hi).
pub fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    // Decimal exponents, so that decades come out exact (10^k is exact for integer k).
    let (a, b) = (lo.log10(), hi.log10());
    (0..n)
        .map(|i| match i {
            0 => lo,
            _ if i + 1 == n => hi,
            _ => 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64),
        })
        .collect()
}

/// Fits C of model 1 (paper Eq. C1; the paper finds C = 1.5, sigma^2 = 0.62).
pub fn fit_c(points: &[FitPoint], opts: &FitOptions) -> Result<FitResult, ModelError> {
    opts.validate()?;
    fit_compression(
        &Sigma2Curve::within(points, Model::One, opts.c_max)?,
        FitTarget::C,
        opts,
    )
}

/// Fits C_2 of model 2 (paper Appendix A; the paper finds C_2 = 7.1, sigma^2 = 1.6).
pub fn fit_c2(points: &[FitPoint], opts: &FitOptions) -> Result<FitResult, ModelError> {
    opts.validate()?;
    fit_compression(
        &Sigma2Curve::within(points, Model::Two, opts.c_max)?,
        FitTarget::C2,
        opts,
    )
}

fn fit_compression(
    curve: &Sigma2Curve,
    what: FitTarget,
    opts: &FitOptions,
) -> Result<FitResult, ModelError> {
    let f = |c: f64| curve.sigma2(c);
    let m = minimise_on_log_grid(&f, what, opts, Some(curve.c_min_feasible()))?;
    Ok(FitResult {
        what,
        best: m.best,
        sigma2_min: m.value,
        curve: m.curve,
        n_points: curve.points.len(),
        n_used: curve.points.len(),
        n_skipped: curve.skipped.values().sum(),
        skipped: curve.skipped.clone(),
        iterations: m.iterations,
        closed_form_best: None,
        c_min_feasible: Some(curve.c_min_feasible()),
    })
}

/// Fits C_con of Eq. 15 with phi_e from model 1 at `opts.c_for_phi_e` (paper Eq. C2; the paper
/// finds C_con = 0.72, sigma_con^2 = 1.2). Points with N_con = 0 (log undefined), with
/// phi_e >= phi_max or that the model cannot describe are skipped and counted per reason.
pub fn fit_c_con(points: &[FitPoint], opts: &FitOptions) -> Result<FitResult, ModelError> {
    opts.validate()?;
    // Residual of Eq. C2 without the constant: y = ln n_data - ln(phi_e x^2).
    let mut ys = Vec::with_capacity(points.len());
    let mut skipped = SkipCounts::new();
    for p in points {
        if let Some(reason) = point_reason(p, true) {
            *skipped.entry(reason).or_insert(0) += 1;
            continue;
        }
        let model = ContactModel::new(&p.material, p.phi_s)?.with_c(opts.c_for_phi_e)?;
        let x = p.a_over_rp;
        match model.phi_e(x) {
            Ok(phi_e) if x <= model.saturation().a_over_rp_max => {
                ys.push(p.n_con_norm.ln() - (phi_e * x * x).ln());
            }
            _ => *skipped.entry(SkipReason::Saturated).or_insert(0) += 1,
        }
    }
    if ys.len() < 2 {
        return Err(too_few(FitTarget::CCon, ys.len(), &skipped));
    }
    // Closed form: d sigma^2/d ln C_con = 0 at ln C_con = mean(y).
    let closed = (ys.iter().sum::<f64>() / ys.len() as f64).exp();
    let f = |k: f64| {
        let ln_k = k.ln();
        Some(ys.iter().map(|y| ((y - ln_k) / LN_10).powi(2)).sum::<f64>())
    };
    let m = minimise_on_log_grid(&f, FitTarget::CCon, opts, None)?;
    if ((m.best - closed) / closed).abs() > 1e-6 {
        return Err(ModelError::NoConvergence {
            what: "C_con fit",
            detail: format!("BrentOpt gave {} but the closed form is {closed}", m.best),
        });
    }
    Ok(FitResult {
        what: FitTarget::CCon,
        best: m.best,
        sigma2_min: m.value,
        curve: m.curve,
        n_points: ys.len(),
        n_used: ys.len(),
        n_skipped: skipped.values().sum(),
        skipped,
        iterations: m.iterations,
        closed_form_best: Some(closed),
        c_min_feasible: None,
    })
}

struct Minimum {
    best: f64,
    value: f64,
    curve: Vec<[f64; 2]>,
    iterations: u64,
}

/// argmin cost in t = ln C; infeasible C (sigma^2 = inf) map to f64::MAX so Brent moves away.
struct LogCost<'a, F: Fn(f64) -> Option<f64>> {
    f: &'a F,
}

impl<F: Fn(f64) -> Option<f64>> CostFunction for LogCost<'_, F> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, t: &f64) -> Result<f64, argmin::core::Error> {
        Ok((self.f)(t.exp()).unwrap_or(f64::MAX))
    }
}

/// Grid scan then BrentOpt between the grid minimum's neighbours, in t = ln C.
fn minimise_on_log_grid<F: Fn(f64) -> Option<f64>>(
    f: &F,
    what: FitTarget,
    opts: &FitOptions,
    c_min_feasible: Option<f64>,
) -> Result<Minimum, ModelError> {
    let grid = log_grid(opts.c_min, opts.c_max, opts.curve_points);
    let values: Vec<Option<f64>> = grid.iter().map(|&c| f(c)).collect();
    let curve: Vec<[f64; 2]> = grid
        .iter()
        .zip(&values)
        .filter_map(|(&c, v)| v.map(|v| [c, v]))
        .collect();
    let (i_min, _) = values
        .iter()
        .enumerate()
        .filter_map(|(i, v)| v.map(|v| (i, v)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or(ModelError::OutOfRange {
            name: "c_max",
            value: opts.c_max,
            allowed: format!(
                "> {} (below it the model cannot reach every data point)",
                c_min_feasible.unwrap_or(0.0)
            ),
        })?;
    let edge = || ModelError::MinimumAtEdge {
        what: what.name(),
        best: grid[i_min],
        lo: opts.c_min,
        hi: opts.c_max,
    };
    if i_min + 1 == grid.len() {
        return Err(edge());
    }
    // Lower neighbour: the previous grid point, or, when that one is infeasible, just above the
    // feasibility limit (sigma^2 diverges there, so the minimum is interior).
    let lo = if i_min == 0 {
        return Err(edge());
    } else if values[i_min - 1].is_some() {
        grid[i_min - 1]
    } else {
        c_min_feasible.unwrap_or(grid[i_min - 1]) * (1.0 + 1e-9)
    };
    let hi = grid[i_min + 1];
    let (t_lo, t_hi) = (lo.ln(), hi.ln());
    // Tolerance on t = ln C: relative sqrt(machine eps) (the useful limit for a minimum) plus an
    // absolute 1e-10 (t is O(1), so this is not the 1e-5 default that stops Brent early).
    let solver = BrentOpt::new(t_lo, t_hi).set_tolerance(f64::EPSILON.sqrt(), 1e-10);
    let res = Executor::new(LogCost { f }, solver)
        .configure(|state| state.max_iters(200))
        .run()?;
    let state = res.state();
    if state.get_termination_reason() != Some(&TerminationReason::SolverConverged) {
        return Err(ModelError::NoConvergence {
            what: "BrentOpt minimisation of sigma^2",
            detail: format!(
                "stopped after {} iterations: {:?}",
                state.get_iter(),
                state.get_termination_reason()
            ),
        });
    }
    let t_best = *state.get_best_param().ok_or(ModelError::NoConvergence {
        what: "BrentOpt minimisation of sigma^2",
        detail: "no best parameter".into(),
    })?;
    let best = t_best.exp();
    let value = f(best).ok_or(ModelError::NoConvergence {
        what: "BrentOpt minimisation of sigma^2",
        detail: format!("ended at an infeasible constant {best}"),
    })?;
    // A minimum pinned to the overall bracket is not a minimum of sigma^2.
    let span = opts.c_max.ln() - opts.c_min.ln();
    if (t_best - opts.c_min.ln()).abs() < 1e-9 * span
        || (opts.c_max.ln() - t_best).abs() < 1e-9 * span
    {
        return Err(ModelError::MinimumAtEdge {
            what: what.name(),
            best,
            lo: opts.c_min,
            hi: opts.c_max,
        });
    }
    Ok(Minimum {
        best,
        value,
        curve,
        iterations: state.get_iter(),
    })
}
