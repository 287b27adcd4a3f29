//! The contact-surface model: phi_e(a/r_p) (paper Eq. 6), v0(a/r_p) (Eq. 14), its inverse,
//! N_con (Eq. 15), model 2 (Appendix A) and the low-velocity power law (Appendix D, corrected).
//!
//! Every formula is evaluated in a cancellation-free form (docs/contact-model.md §2):
//! with x = a/r_p and s = sqrt(1 - x^2),
//!
//! * V_r / r_p^3 = (2 pi/3) (1 - s)^2 (2 + s) = (2 pi/3) x^4 (2 + s)/(1 + s)^2   (Eq. 4),
//! * model 1: phi_e = phi_s (1 + eps), eps = V_r/(C a^3) = (2 pi/(3C)) x (2 + s)/(1 + s)^2,
//! * model 2: eps = V_r/(C_2 a^2 delta) = (2 pi/(3 C_2)) (2 + s)/(1 + s), delta/r_p = x^2/(1 + s),
//! * the bracket of Eq. 14, with u = 1/phi - 1/phi_max:
//!   u_e^-2 - u_s^-2 = (u_s - u_e)(u_s + u_e)/(u_e u_s)^2 and u_s - u_e = eps/phi_e exactly
//!   (evaluated with w = phi_s u, which is O(1) even for phi_s = 1e-300),
//!
//! and v0 is computed through its logarithm, so a/r_p = 1e-300 neither underflows nor loses digits.

use std::f64::consts::{PI, SQRT_2};

use jkr_contact::Material;
use serde::{Deserialize, Serialize};

use crate::error::{check_open, check_positive, ModelError};
use crate::saturation::SaturationKind;

/// Closest-packing filling factor phi_max = sqrt(2) pi / 6 = 0.7405 (paper Eq. 5).
pub const PHI_MAX: f64 = SQRT_2 * PI / 6.0;
/// The paper's best-fit C of model 1 (Section 4.1.2).
pub const C_DEFAULT: f64 = 1.5;
/// The paper's best-fit C_con (Section 4.2).
pub const C_CON_DEFAULT: f64 = 0.72;
/// The paper's best-fit C_2 of model 2 (Appendix A).
pub const C2_DEFAULT: f64 = 7.1;

/// Which compressed-volume assumption.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Model {
    /// Compressed volume C a^3 (paper Eqs. 6 and 14).
    One,
    /// Compressed volume C_2 a^2 delta (paper Appendix A, Eqs. A3-A4).
    Two,
}

impl Model {
    /// The paper's best-fit constant for this model (C = 1.5 or C_2 = 7.1).
    pub fn default_constant(self) -> f64 {
        match self {
            Model::One => C_DEFAULT,
            Model::Two => C2_DEFAULT,
        }
    }
}

/// The end of the model's domain for one (material, phi_s, constant).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Saturation {
    /// Why the domain ends.
    pub kind: SaturationKind,
    /// The largest a/r_p with phi_e < phi_max (1 for `PebbleRadius`).
    pub a_over_rp_max: f64,
    /// v0 there (cm/s), the largest v0 the inverse can reach.
    pub v0_max_cm_s: f64,
}

/// The solution of the inverse problem at one collision velocity.
///
/// When `saturated` is true the requested v0 exceeds [`Saturation::v0_max_cm_s`]; the fields then
/// hold the model's limiting state (a/r_p = `a_over_rp_max`, its phi_e and n_con_norm), never NaN.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactSolution {
    /// Contact radius over pebble radius.
    pub a_over_rp: f64,
    /// Filling factor of the compressed region (Eq. 6, or Eq. A3 for model 2).
    pub phi_e: f64,
    /// N_con (r_p/r0)^-2 = C_con phi_e (a/r_p)^2 (Eq. 15; the paper's Fig. 6 axis).
    pub n_con_norm: f64,
    /// True when v0 is beyond the reachable maximum (see [`Saturation`]).
    pub saturated: bool,
}

/// The analytic contact model for one material and initial filling factor phi_s.
///
/// Build with [`ContactModel::new`] (model 1, C = 1.5, C_con = 0.72), then adjust with
/// [`with_c`](Self::with_c), [`with_c_con`](Self::with_c_con), [`with_model`](Self::with_model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactModel {
    model: Model,
    phi_s: f64,
    c: f64,
    c_con: f64,
    /// 2 E_roll / m0 (cm^2 s^-2), the velocity scale of Eq. 14.
    two_e_over_m0: f64,
    /// phi_max - phi_s, computed once (exact for phi_s near phi_max by Sterbenz).
    dphi_max: f64,
    /// w_s = phi_s u_s = phi_s (1/phi_s - 1/phi_max) = (phi_max - phi_s)/phi_max.
    w_s: f64,
    saturation: Saturation,
}

/// Validated phi_s: finite, 0 < phi_s < phi_max.
fn check_phi(name: &'static str, phi: f64) -> Result<f64, ModelError> {
    check_open(name, phi, 0.0, PHI_MAX)
}

/// s = sqrt(1 - x^2) with 1 - x^2 = (1 - x)(1 + x) so that it stays accurate as x -> 1.
#[inline]
pub(crate) fn s_of(x: f64) -> f64 {
    ((1.0 - x) * (1.0 + x)).max(0.0).sqrt()
}

impl ContactModel {
    /// Model 1 with the paper's constants C = 1.5, C_con = 0.72 for `material` at `phi_s`.
    ///
    /// Errors: `phi_s` outside (0, phi_max), or an invalid material.
    pub fn new(material: &Material, phi_s: f64) -> Result<Self, ModelError> {
        material.validate()?;
        let phi_s = check_phi("phi_s", phi_s)?;
        let two_e_over_m0 = 2.0 * material.rolling_energy_erg() / material.monomer_mass_g();
        let dphi_max = PHI_MAX - phi_s;
        let mut m = Self {
            model: Model::One,
            phi_s,
            c: C_DEFAULT,
            c_con: C_CON_DEFAULT,
            two_e_over_m0,
            dphi_max,
            w_s: dphi_max / PHI_MAX,
            saturation: Saturation {
                kind: SaturationKind::PebbleRadius,
                a_over_rp_max: 1.0,
                v0_max_cm_s: f64::INFINITY,
            },
        };
        m.saturation = m.find_saturation()?;
        Ok(m)
    }

    /// Sets the model's compression constant: C for model 1, C_2 for model 2 (> 0).
    pub fn with_c(mut self, c: f64) -> Result<Self, ModelError> {
        self.c = check_positive("c", c)?;
        self.saturation = self.find_saturation()?;
        Ok(self)
    }

    /// Sets C_con of Eq. 15 (> 0).
    pub fn with_c_con(mut self, c_con: f64) -> Result<Self, ModelError> {
        self.c_con = check_positive("c_con", c_con)?;
        Ok(self)
    }

    /// Switches the model and resets the compression constant to that model's paper value
    /// (C = 1.5 or C_2 = 7.1); call [`with_c`](Self::with_c) afterwards to override it.
    pub fn with_model(mut self, model: Model) -> Result<Self, ModelError> {
        self.model = model;
        self.c = model.default_constant();
        self.saturation = self.find_saturation()?;
        Ok(self)
    }

    /// Switches the model and sets its constant in one step (model 2 with a large C_2 admits
    /// phi_s that the default C_2 = 7.1 does not, so the two-step form could fail).
    pub fn with_model_and_c(mut self, model: Model, c: f64) -> Result<Self, ModelError> {
        self.model = model;
        self.c = check_positive("c", c)?;
        self.saturation = self.find_saturation()?;
        Ok(self)
    }

    /// The model variant.
    pub fn model(&self) -> Model {
        self.model
    }
    /// Initial filling factor phi_s.
    pub fn phi_s(&self) -> f64 {
        self.phi_s
    }
    /// The compression constant (C or C_2).
    pub fn c(&self) -> f64 {
        self.c
    }
    /// C_con of Eq. 15.
    pub fn c_con(&self) -> f64 {
        self.c_con
    }
    /// Where the domain of a/r_p ends and the largest reachable v0.
    pub fn saturation(&self) -> Saturation {
        self.saturation
    }

    /// The per-(material, phi_s) constants of Eq. 14: (phi_s, phi_max - phi_s, w_s, 2 E_roll/m0).
    pub(crate) fn eq14_constants(&self) -> (f64, f64, f64, f64) {
        (self.phi_s, self.dphi_max, self.w_s, self.two_e_over_m0)
    }

    /// eps = phi_e/phi_s - 1 = V_r / (compressed volume) at x = a/r_p (stable forms).
    #[inline]
    fn eps(&self, x: f64) -> f64 {
        shape_eps(self.model, x) / self.c
    }

    /// True when phi_e(x) < phi_max, in both forms that enter the model: the reported
    /// phi_e = phi_s (1 + eps) and the gap phi_max - phi_e = (phi_max - phi_s) - phi_s eps used by
    /// Eq. 14 (they can disagree by an ulp; the domain ends where either says so).
    #[inline]
    fn below_close_packing(&self, x: f64) -> bool {
        let eps = self.eps(x);
        self.dphi_max - self.phi_s * eps > 0.0 && self.phi_s * (1.0 + eps) < PHI_MAX
    }

    /// Finds the end of the domain: a/r_p = 1, or the largest double with phi_e < phi_max.
    fn find_saturation(&self) -> Result<Saturation, ModelError> {
        // Model 2 already has phi_e(0+) = phi_s (1 + pi/C_2) (paper Eq. A3 as a -> 0).
        let tiny = f64::MIN_POSITIVE;
        if !self.below_close_packing(tiny) {
            return Err(ModelError::Model2NoSolution {
                phi_s: self.phi_s,
                c2: self.c,
                phi_s_max: PHI_MAX / (1.0 + PI / self.c),
            });
        }
        let (kind, x_max) = if self.below_close_packing(1.0) {
            (SaturationKind::PebbleRadius, 1.0)
        } else {
            // eps(x) increases monotonically; bisect on the bit patterns of positive doubles
            // (ordered like the values) down to two adjacent doubles: lo valid, hi not.
            let (mut lo, mut hi) = (tiny.to_bits(), 1.0f64.to_bits());
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if self.below_close_packing(f64::from_bits(mid)) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            (SaturationKind::ClosePacking, f64::from_bits(lo))
        };
        let v0_max = self.ln_v0(x_max).exp();
        Ok(Saturation {
            kind,
            a_over_rp_max: x_max,
            v0_max_cm_s: v0_max,
        })
    }

    /// ln v0 at x (must be valid: 0 < x <= a_over_rp_max). Paper Eq. 14 / A4 in log form.
    #[inline]
    fn ln_v0(&self, x: f64) -> f64 {
        self.ln_v0_and_slope(x).0
    }

    /// (ln v0, d ln v0 / d ln x) at x. Paper Eq. 14 (model 1) or A4 (model 2):
    /// v0^2 = (2 c E_roll/m0) (1 + eps) W(x) D, W = x^3 (model 1) or x^2 delta/r_p (model 2),
    /// D = u_e^-2 - u_s^-2 computed without cancellation.
    fn ln_v0_and_slope(&self, x: f64) -> (f64, f64) {
        let s = s_of(x);
        let (shape, x_dshape) = shape_eps_and_log_derivative(self.model, x, s);
        let eps = shape / self.c;
        let x_deps = x_dshape / self.c;
        let (_, w_e, ln_d) = bracket_terms(self.phi_s, self.dphi_max, self.w_s, eps);
        let w_s = self.w_s;
        let (ln_w, dln_w) = compressed_volume_log(self.model, x, s);
        let ln_v0 = 0.5 * ((self.two_e_over_m0 * self.c).ln() + eps.ln_1p() + ln_w + ln_d);
        // dD/d eps = 2 phi_s u_e^-3/phi_e^2; with D as above, (x deps/dx) d ln D/d eps
        // = (d ln g/d ln x) 2 phi_s u_s^2/(phi_e u_e (u_s + u_e))
        // = (d ln g/d ln x) 2 w_s^2/((1 + eps) w_e (w_s + w_e)): no D, so no underflow.
        let dln_g = x_dshape / shape;
        let d_term = dln_g * 2.0 * w_s * w_s / ((1.0 + eps) * w_e * (w_s + w_e));
        let slope = 0.5 * (x_deps / (1.0 + eps) + dln_w + d_term);
        (ln_v0, slope)
    }

    fn check_x(&self, a_over_rp: f64) -> Result<f64, ModelError> {
        if !(a_over_rp.is_finite() && a_over_rp > 0.0 && a_over_rp <= 1.0) {
            return Err(ModelError::OutOfRange {
                name: "a_over_rp",
                value: a_over_rp,
                allowed: "finite, in (0, 1]".into(),
            });
        }
        if a_over_rp > self.saturation.a_over_rp_max {
            return Err(ModelError::BeyondClosePacking {
                a_over_rp,
                phi_s: self.phi_s,
                a_over_rp_max: self.saturation.a_over_rp_max,
            });
        }
        Ok(a_over_rp)
    }

    /// phi_e(a/r_p) (paper Eq. 6; Eq. A3 for model 2), for a/r_p in (0, 1].
    ///
    /// Values beyond the domain (a/r_p > `a_over_rp_max`) come back as computed (>= phi_max),
    /// so that callers can see by how much the model is exceeded.
    pub fn phi_e(&self, a_over_rp: f64) -> Result<f64, ModelError> {
        if !(a_over_rp.is_finite() && a_over_rp > 0.0 && a_over_rp <= 1.0) {
            return Err(ModelError::OutOfRange {
                name: "a_over_rp",
                value: a_over_rp,
                allowed: "finite, in (0, 1]".into(),
            });
        }
        Ok(self.phi_s * (1.0 + self.eps(a_over_rp)))
    }

    /// v0(a/r_p) in cm/s (paper Eq. 14; Eq. A4 for model 2).
    ///
    /// Errors: a/r_p outside (0, 1] or beyond `a_over_rp_max` (phi_e would reach phi_max).
    pub fn v0_cm_s(&self, a_over_rp: f64) -> Result<f64, ModelError> {
        let x = self.check_x(a_over_rp)?;
        Ok(self.ln_v0(x).exp())
    }

    /// d ln v0 / d ln(a/r_p) at a/r_p (the local power-law index; 2 at small a/r_p).
    pub fn log_slope(&self, a_over_rp: f64) -> Result<f64, ModelError> {
        let x = self.check_x(a_over_rp)?;
        Ok(self.ln_v0_and_slope(x).1)
    }

    /// N_con (r_p/r0)^-2 = C_con phi_e (a/r_p)^2 (paper Eq. 15 normalised as on Fig. 6).
    pub fn n_con_norm(&self, a_over_rp: f64) -> Result<f64, ModelError> {
        Ok(self.c_con * self.phi_e(a_over_rp)? * a_over_rp * a_over_rp)
    }

    /// N_con = C_con phi_e (a/r0)^2 (paper Eq. 15) for a pebble of radius `r_p_cm` made of
    /// monomers of radius `r0_cm`.
    pub fn n_con(&self, a_over_rp: f64, r_p_cm: f64, r0_cm: f64) -> Result<f64, ModelError> {
        let r_p = check_positive("r_p_cm", r_p_cm)?;
        let r0 = check_positive("r0_cm", r0_cm)?;
        Ok(self.n_con_norm(a_over_rp)? * (r_p / r0).powi(2))
    }

    /// The inverse a/r_p(v0) with saturation reported in the solution (never NaN).
    ///
    /// Errors: v0 not finite or <= 0, or a non-converged solve.
    pub fn contact(&self, v0_cm_s: f64) -> Result<ContactSolution, ModelError> {
        let v0 = check_positive("v0_cm_s", v0_cm_s)?;
        let (x, saturated) = match self.solve(v0)? {
            Some(x) => (x, false),
            None => (self.saturation.a_over_rp_max, true),
        };
        let phi_e = self.phi_s * (1.0 + self.eps(x));
        Ok(ContactSolution {
            a_over_rp: x,
            phi_e,
            n_con_norm: self.c_con * phi_e * x * x,
            saturated,
        })
    }

    /// The strict inverse: a/r_p(v0), or `ModelError::Saturated` beyond the reachable maximum.
    pub fn a_over_rp(&self, v0_cm_s: f64) -> Result<f64, ModelError> {
        let v0 = check_positive("v0_cm_s", v0_cm_s)?;
        self.solve(v0)?.ok_or(ModelError::Saturated {
            v0_cm_s: v0,
            v0_max_cm_s: self.saturation.v0_max_cm_s,
            a_over_rp_max: self.saturation.a_over_rp_max,
            kind: self.saturation.kind,
        })
    }

    /// Safeguarded Newton on F(t) = ln v0(e^t) - ln v0_target, t = ln(a/r_p), with the bracket
    /// (lo, hi) kept from the signs of F. `None` when v0 > v0_max (saturated).
    fn solve(&self, v0: f64) -> Result<Option<f64>, ModelError> {
        let target = v0.ln();
        let x_max = self.saturation.a_over_rp_max;
        let (f_max, _) = self.ln_v0_and_slope(x_max);
        if target > f_max {
            return Ok(None);
        }
        if target == f_max {
            return Ok(Some(x_max));
        }
        let t_max = x_max.ln();
        // Start from the leading-order power law (exact as v0 -> 0), clamped into the domain.
        let guess = self.ln_power_law_x(v0);
        let mut t = if guess.is_finite() {
            guess.min(t_max)
        } else {
            t_max
        };
        let t_floor = f64::MIN_POSITIVE.ln();
        let (mut lo, mut hi) = (f64::NEG_INFINITY, t_max);
        // The evaluated end points in x (x_lo = 0 until a lower bracket is found).
        let (mut x_lo, mut x_hi) = (0.0f64, x_max);
        for _ in 0..200 {
            let x = t.exp().min(x_max);
            let (ln_v, slope) = self.ln_v0_and_slope(x);
            let f = ln_v - target;
            // |F| <= 1e-13 means v0 itself is reproduced to 1e-13 relative (the evaluation of
            // ln v0 carries ~1e-14 of rounding from terms as large as |3 ln x| ~ 100).
            if f.abs() <= 1e-13 {
                return Ok(Some(x));
            }
            if f < 0.0 {
                (lo, x_lo) = (t, x);
            } else {
                (hi, x_hi) = (t, x);
            }
            let newton = t - f / slope;
            let next = if lo == f64::NEG_INFINITY {
                // No lower bracket yet, so f > 0 and Newton moves down. The slope is >= 2
                // everywhere, so the step is mild; bound it and stay above the smallest double.
                if newton.is_finite() && newton < t {
                    newton.max(t - 50.0).max(t_floor)
                } else {
                    (t - 1.0).max(t_floor)
                }
            } else if newton.is_finite() && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if next <= lo || next >= hi {
                // Adjacent doubles in t = ln x are ~30 doubles apart in x: where v0 is steep
                // (phi_e near phi_max) finish by bisecting the bit patterns of x itself.
                return Ok(Some(self.bisect_bits(x_lo, x_hi, target)));
            }
            if next.exp().min(x_max) == x {
                // The step moves t but not x: near x = 1 the doubles of t = ln x are far finer
                // than those of x, and where v0 is steep (close packing just below x = 1,
                // d ln v0/d ln x ~ 1e16) Newton creeps by one double of t per iteration.
                // Bisect the bit patterns of x (from 0 when no lower bracket is known yet).
                return Ok(Some(self.bisect_bits(x_lo, x_hi, target)));
            }
            t = next;
        }
        Err(ModelError::NoConvergence {
            what: "inverse a/r_p(v0)",
            detail: format!(
                "v0 = {v0} cm/s, phi_s = {}, c = {}: 200 iterations",
                self.phi_s, self.c
            ),
        })
    }

    /// Bisects [x_lo, x_hi] (F(x_lo) < 0 <= F(x_hi)) down to adjacent doubles and returns the
    /// end with the smaller |F|.
    fn bisect_bits(&self, x_lo: f64, x_hi: f64, target: f64) -> f64 {
        let (mut lo, mut hi) = (x_lo.to_bits(), x_hi.to_bits());
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if self.ln_v0(f64::from_bits(mid)) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (xl, xh) = (f64::from_bits(lo), f64::from_bits(hi));
        if xl > 0.0 && (self.ln_v0(xl) - target).abs() < (self.ln_v0(xh) - target).abs() {
            xl
        } else {
            xh
        }
    }

    /// Leading-order coefficient K of v0 = K (a/r_p)^2 as a -> 0 (derived in
    /// docs/contact-model.md §4, independent of the paper's Appendix D):
    /// model 1: K = sqrt(2 pi E_roll/m0) phi_s (1 - phi_s/phi_max)^(-3/2) (independent of C);
    /// model 2: K = sqrt((C_2 E_roll/m0)(1 + eps0) D(eps0)), eps0 = pi/C_2.
    pub fn power_law_coefficient_cm_s(&self) -> f64 {
        self.ln_power_law_coefficient().exp()
    }

    /// ln K, evaluated in logs so that no phi_s in (0, phi_max) overflows.
    fn ln_power_law_coefficient(&self) -> f64 {
        match self.model {
            Model::One => {
                0.5 * (PI * self.two_e_over_m0).ln() + self.phi_s.ln() - 1.5 * self.w_s.ln()
            }
            Model::Two => {
                // v0^2 -> (2 C_2 E_roll/m0)(1 + eps0)(x^4/2) D(eps0): delta/r_p -> x^2/2.
                let eps0 = PI / self.c;
                let (_, _, ln_d) = bracket_terms(self.phi_s, self.dphi_max, self.w_s, eps0);
                0.5 * ((0.5 * self.two_e_over_m0 * self.c).ln() + eps0.ln_1p() + ln_d)
            }
        }
    }

    /// ln of the power-law a/r_p at v0.
    fn ln_power_law_x(&self, v0: f64) -> f64 {
        0.5 * (v0.ln() - self.ln_power_law_coefficient())
    }

    /// The low-velocity power law a/r_p = (v0/K)^(1/2) (the corrected Appendix D, see
    /// [`power_law_coefficient_cm_s`](Self::power_law_coefficient_cm_s)). Its relative error
    /// against the full model goes to 0 as v0 -> 0.
    pub fn power_law_a_over_rp(&self, v0_cm_s: f64) -> Result<f64, ModelError> {
        let v0 = check_positive("v0_cm_s", v0_cm_s)?;
        Ok(self.ln_power_law_x(v0).exp())
    }

    /// The paper's printed Appendix D law (Eq. D4, model 1):
    /// a/r_p = (3 m0/(4 pi E_roll))^(1/4) (1 - phi_s/phi_max)^(3/4) (v0/phi_s)^(1/2).
    /// It is (3/2)^(1/4) = 1.107 times the true small-v0 limit (docs/contact-model.md §4).
    pub fn paper_power_law_a_over_rp(&self, v0_cm_s: f64) -> Result<f64, ModelError> {
        let v0 = check_positive("v0_cm_s", v0_cm_s)?;
        let e_over_m0 = 0.5 * self.two_e_over_m0;
        Ok((3.0 / (4.0 * PI * e_over_m0)).powf(0.25)
            * (self.dphi_max / PHI_MAX).powf(0.75)
            * (v0 / self.phi_s).sqrt())
    }

    /// The velocity below which the paper claims its power law is within ~50%:
    /// v0 = sqrt(4 pi E_roll/(3 m0)) phi_s (paper Eq. D5).
    pub fn paper_power_law_validity_cm_s(&self) -> f64 {
        (4.0 * PI * 0.5 * self.two_e_over_m0 / 3.0).sqrt() * self.phi_s
    }
}

/// c * eps(x): V_r over the compressed volume divided by the constant (stable forms).
#[inline]
pub(crate) fn shape_eps(model: Model, x: f64) -> f64 {
    shape_eps_and_log_derivative(model, x, s_of(x)).0
}

/// (g(x), x g'(x)) with eps = g/c:
/// model 1: g = (2 pi/3) x (2 + s)/(1 + s)^2, x g' = g + (2 pi/3) x^3 (3 + s)/(s (1 + s)^3);
/// model 2: g = (2 pi/3)(2 + s)/(1 + s),      x g' = (2 pi/3) x^2/(s (1 + s)^2).
/// The derivative is infinite at x = 1 (s = 0); the root finder then bisects.
#[inline]
pub(crate) fn shape_eps_and_log_derivative(model: Model, x: f64, s: f64) -> (f64, f64) {
    const K: f64 = 2.0 * PI / 3.0;
    let p = 1.0 + s;
    match model {
        Model::One => {
            let g = K * x * (2.0 + s) / (p * p);
            (g, g + K * x * x * x * (3.0 + s) / (s * p * p * p))
        }
        Model::Two => (K * (2.0 + s) / p, K * x * x / (s * p * p)),
    }
}

/// (phi_e, w_e, ln D) for eps = phi_e/phi_s - 1, with D = u_e^-2 - u_s^-2 the bracket of paper
/// Eq. 14, u = 1/phi - 1/phi_max. Cancellation-free and overflow-free: with w = phi_s u (O(1)),
/// w_s = (phi_max - phi_s)/phi_max, w_e = ((phi_max - phi_s) - phi_s eps)/((1 + eps) phi_max),
/// D = phi_s^2 (w_s - w_e)(w_s + w_e)/(w_e w_s)^2 and w_s - w_e = eps/(1 + eps) exactly.
/// Requires phi_e < phi_max (w_e > 0).
#[inline]
pub(crate) fn bracket_terms(phi_s: f64, dphi_max: f64, w_s: f64, eps: f64) -> (f64, f64, f64) {
    let phi_e = phi_s * (1.0 + eps);
    let w_e = (dphi_max - phi_s * eps) / ((1.0 + eps) * PHI_MAX);
    let ln_d =
        2.0 * phi_s.ln() + eps.ln() - eps.ln_1p() + (w_s + w_e).ln() - 2.0 * (w_e.ln() + w_s.ln());
    (phi_e, w_e, ln_d)
}

/// (ln W, d ln W/d ln x) for the compressed volume over c r_p^3: W = x^3 (model 1, paper Eq. 14)
/// or W = x^2 delta/r_p = x^4/(1 + s) (model 2, Eq. A4, delta/r_p = 1 - s = x^2/(1 + s)).
#[inline]
pub(crate) fn compressed_volume_log(model: Model, x: f64, s: f64) -> (f64, f64) {
    match model {
        Model::One => (3.0 * x.ln(), 3.0),
        Model::Two => (4.0 * x.ln() - (1.0 + s).ln(), 4.0 + x * x / (s * (1.0 + s))),
    }
}

/// Dimensionless volume loss V_r / r_p^3 of the two truncated spheres (paper Eq. 4), stable form
/// (2 pi/3) x^4 (2 + s)/(1 + s)^2.
pub fn volume_loss_over_rp3(a_over_rp: f64) -> Result<f64, ModelError> {
    if !(a_over_rp.is_finite() && a_over_rp > 0.0 && a_over_rp <= 1.0) {
        return Err(ModelError::OutOfRange {
            name: "a_over_rp",
            value: a_over_rp,
            allowed: "finite, in (0, 1]".into(),
        });
    }
    let x = a_over_rp;
    let s = s_of(x);
    Ok(2.0 * PI / 3.0 * x.powi(4) * (2.0 + s) / ((1.0 + s) * (1.0 + s)))
}

/// Compressive strength P_comp(phi) = (E_roll/r0^3)(1/phi - 1/phi_max)^-3 in dyn cm^-2
/// (paper Eq. 5, Tatsuuma et al. 2023), written as (E_roll/r0^3)(phi phi_max/(phi_max - phi))^3.
///
/// Errors: phi outside (0, phi_max), or an invalid material.
pub fn compressive_strength_dyn_cm2(material: &Material, phi: f64) -> Result<f64, ModelError> {
    material.validate()?;
    let phi = check_phi("phi", phi)?;
    let scale = material.rolling_energy_erg() / material.r0_cm.powi(3);
    Ok(scale * (phi * PHI_MAX / (PHI_MAX - phi)).powi(3))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// Expected: docs/physics.md §3.3 table, P_comp(ice, 0.1) = 732 Pa = 7320 dyn/cm^2 (3 digits),
    /// silicate 366 Pa; ice phi = 0.4: 3.12e5 Pa.
    #[test]
    fn compressive_strength_reference_values() {
        let p = compressive_strength_dyn_cm2(&Material::ice(), 0.1).unwrap();
        assert!(rel(p, 7320.0) < 1e-3, "{p}");
        let p = compressive_strength_dyn_cm2(&Material::silicate(), 0.1).unwrap();
        assert!(rel(p, 3660.0) < 2e-3, "{p}");
        let p = compressive_strength_dyn_cm2(&Material::ice(), 0.4).unwrap();
        assert!(rel(p, 3.12e6) < 2e-3, "{p}");
        assert!(compressive_strength_dyn_cm2(&Material::ice(), PHI_MAX).is_err());
    }

    /// Expected: the literal Eq. 4 at x = 0.5 (no cancellation there), to 1e-14.
    #[test]
    fn stable_volume_loss_matches_literal_form() {
        for x in [0.3f64, 0.5, 0.9, 1.0] {
            let lit = 2.0 * PI / 3.0 * (2.0 - (2.0 + x * x) * (1.0 - x * x).sqrt());
            assert!(rel(volume_loss_over_rp3(x).unwrap(), lit) < 1e-13);
        }
    }

    /// Expected: the analytic d ln v0/d ln x (used by Newton and as the condition number) equals a
    /// central difference with h = 1e-5 in ln x, to 1e-7 relative (truncation ~h^2).
    #[test]
    fn analytic_log_slope_matches_finite_difference() {
        for model in [Model::One, Model::Two] {
            for phi_s in [1e-3, 0.1, 0.3, 0.5] {
                let m = ContactModel::new(&Material::ice(), phi_s)
                    .unwrap()
                    .with_model(model)
                    .unwrap();
                let x_max = m.saturation().a_over_rp_max;
                for w in [1e-9, 1e-4, 0.1, 0.5, 0.9] {
                    let x = w * x_max;
                    let h: f64 = 1e-5;
                    let fd = (m.ln_v0(x * h.exp()) - m.ln_v0(x * (-h).exp())) / (2.0 * h);
                    let an = m.log_slope(x).unwrap();
                    assert!(
                        rel(an, fd) < 1e-7,
                        "{model:?} phi {phi_s} x {x}: {an} vs {fd}"
                    );
                }
            }
        }
    }
}
