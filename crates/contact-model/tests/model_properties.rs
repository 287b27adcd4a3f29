//! Properties of the model over its whole domain (issue 5 'Tests'): round trip, monotonicity,
//! finiteness, saturation, and the small-a/r_p limit derived independently of the paper.

use std::f64::consts::PI;

use contact_model::{ContactModel, Material, Model, ModelError, SaturationKind, PHI_MAX};
use proptest::prelude::*;

fn material(ice: bool) -> Material {
    if ice {
        Material::ice()
    } else {
        Material::silicate()
    }
}

/// Largest phi_s tested by the round trip: phi_max (1 - 1e-6). Closer to phi_max the problem's
/// own condition number d ln v0/d ln x times one ulp of x exceeds 1e-10 (see `near_phi_max`).
const PHI_TOP: f64 = PHI_MAX * (1.0 - 1e-6);

fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

/// phi_s in [1e-3, PHI_TOP], dense near both ends: phi_s = PHI_MAX - (PHI_MAX - 1e-3) w with w
/// log-uniform.
fn phi_s_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![
        log_uniform(1e-3, PHI_TOP),
        log_uniform(1e-6, 1.0).prop_map(|w| (PHI_MAX - (PHI_MAX - 1e-3) * w).min(PHI_TOP)),
    ]
}

fn build(ice: bool, phi_s: f64, c: f64, two: bool) -> Result<ContactModel, ModelError> {
    let m = ContactModel::new(&material(ice), phi_s)?;
    if two {
        m.with_model_and_c(Model::Two, c)
    } else {
        m.with_c(c)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// v0(a/r_p(v0)) == v0 to 1e-10 relative (issue 5) for v0 in [1e-8, 1e5] cm/s,
    /// phi_s in [1e-3, phi_max(1 - 1e-6)], C in [0.3, 10]; saturated only beyond v0_max.
    /// Near phi_max the bound widens by the conditioning of v0 itself: Eq. 14's bracket
    /// 1/phi_s - 1/phi_max amplifies one ulp by A = phi_max/(phi_max - phi_s), and the solver
    /// cannot reproduce v0 better than it can evaluate it (16 ulp x A; a 20 000-case run
    /// found 1.4e-10 at phi_s = phi_max (1 - 2.2e-6), A = 4.5e5).
    #[test]
    fn round_trip_model_1(ice: bool, phi_s in phi_s_strategy(), lv in -8.0f64..5.0, c in log_uniform(0.3, 10.0)) {
        let m = build(ice, phi_s, c, false).unwrap();
        let v0 = 10f64.powf(lv);
        let s = m.contact(v0).unwrap();
        prop_assert!(s.a_over_rp.is_finite() && s.phi_e.is_finite() && s.n_con_norm.is_finite());
        prop_assert!(s.a_over_rp > 0.0 && s.a_over_rp <= 1.0);
        prop_assert!(s.phi_e >= phi_s && s.phi_e < PHI_MAX);
        let sat = m.saturation();
        if s.saturated {
            prop_assert!(v0 > sat.v0_max_cm_s);
            prop_assert_eq!(s.a_over_rp, sat.a_over_rp_max);
        } else {
            prop_assert!(v0 <= sat.v0_max_cm_s);
            let back = m.v0_cm_s(s.a_over_rp).unwrap();
            let tol = 1e-10 + 16.0 * f64::EPSILON * PHI_MAX / (PHI_MAX - phi_s);
            prop_assert!((back / v0 - 1.0).abs() <= tol, "v0 {} -> x {} -> {}", v0, s.a_over_rp, back);
        }
    }

    /// The same for model 2 (phi_s below its limit phi_max/(1 + pi/C_2), minus a margin).
    #[test]
    fn round_trip_model_2(ice: bool, frac in log_uniform(1e-3, 1.0 - 1e-6), lv in -8.0f64..5.0, c2 in log_uniform(1.0, 50.0)) {
        let phi_s = frac * PHI_MAX / (1.0 + PI / c2);
        let m = build(ice, phi_s, c2, true).unwrap();
        let v0 = 10f64.powf(lv);
        let s = m.contact(v0).unwrap();
        prop_assert!(s.a_over_rp.is_finite() && s.phi_e.is_finite() && s.phi_e < PHI_MAX);
        if !s.saturated {
            let back = m.v0_cm_s(s.a_over_rp).unwrap();
            prop_assert!((back / v0 - 1.0).abs() <= 1e-10, "v0 {} -> x {} -> {}", v0, s.a_over_rp, back);
        } else {
            prop_assert!(v0 > m.saturation().v0_max_cm_s);
        }
    }

    /// The other direction, over a/r_p from 1e-12 to the end of the domain: a/r_p(v0(x)) = x
    /// to max((1e-13 + rounding of v0) / (d ln v0/d ln x), 8 ulp) relative in x (v0 is steep
    /// near phi_max, so x is well determined there, but evaluating v0 itself there loses digits:
    /// 1/phi_s - 1/phi_max in Eq. 14 amplifies one ulp by phi_max/(phi_max - phi_s); a CI run
    /// found 5e-14 at phi_s = phi_max (1 - 2.2e-4), above the bound without that term).
    #[test]
    fn inverse_recovers_a_over_rp(ice: bool, phi_s in phi_s_strategy(), w in 0.0f64..1.0, c in log_uniform(0.3, 10.0)) {
        let m = ContactModel::new(&material(ice), phi_s).unwrap().with_c(c).unwrap();
        let x_max = m.saturation().a_over_rp_max;
        let x = (1e-12f64.ln() + w * (x_max.ln() - 1e-12f64.ln())).exp().min(x_max);
        let v0 = m.v0_cm_s(x).unwrap();
        let s = m.contact(v0).unwrap();
        prop_assert!(!s.saturated);
        // |d ln x| = |d ln v0| / slope, slope >= 2; the solver stops at a computed
        // |d ln v0| <= 1e-13, and ln v0 is evaluated to 8 ulp times the cancellation factor of
        // Eq. 14's bracket plus the rounding of its log terms, as large as 3 |ln x| (a
        // 20 000-case run found 5.2e-14 at x = 7e-5, slope 2, above the bound without them).
        let rounding_v0 = 8.0 * f64::EPSILON * (PHI_MAX / (PHI_MAX - phi_s) + 1.0 + 3.0 * x.ln().abs());
        let tol = ((1e-13 + rounding_v0) / m.log_slope(x).unwrap()).max(8.0 * f64::EPSILON);
        prop_assert!((s.a_over_rp / x - 1.0).abs() <= tol, "x {} -> v0 {} -> {}", x, v0, s.a_over_rp);
    }

    /// a/r_p increases with v0 (strictly while unsaturated) and decreases with phi_s.
    #[test]
    fn monotonic_in_v0_and_phi_s(ice: bool, phi_s in phi_s_strategy(), lv in -8.0f64..5.0, dl in 1e-6f64..2.0, dphi in 1e-6f64..0.5) {
        let m = ContactModel::new(&material(ice), phi_s).unwrap();
        let (v1, v2) = (10f64.powf(lv), 10f64.powf(lv + dl));
        let (s1, s2) = (m.contact(v1).unwrap(), m.contact(v2).unwrap());
        prop_assert!(s1.a_over_rp <= s2.a_over_rp);
        if !s2.saturated {
            prop_assert!(s1.a_over_rp < s2.a_over_rp);
        }
        let phi2 = phi_s + dphi * (PHI_TOP - phi_s);
        let m2 = ContactModel::new(&material(ice), phi2).unwrap();
        prop_assert!(m2.contact(v1).unwrap().a_over_rp <= s1.a_over_rp);
    }

    /// No NaN or inf escapes for any finite input: every call returns a finite value or an error.
    #[test]
    fn no_nan_or_inf(phi_s in prop_oneof![-1.0f64..1.0, log_uniform(1e-300, 0.7404)], x in prop_oneof![-1.0f64..2.0, log_uniform(1e-300, 1.0)], lv in -300.0f64..300.0, c in log_uniform(1e-3, 1e3), two: bool) {
        if let Ok(m) = build(true, phi_s, c, two) {
            let v0 = 10f64.powf(lv);
            if let Ok(s) = m.contact(v0) {
                prop_assert!(s.a_over_rp.is_finite() && s.phi_e.is_finite() && s.n_con_norm.is_finite());
            }
            let values = [m.v0_cm_s(x), m.phi_e(x), m.n_con_norm(x), m.power_law_a_over_rp(v0), m.log_slope(x)];
            for v in values.into_iter().flatten() {
                prop_assert!(v.is_finite(), "phi_s {} x {} v0 {} -> {}", phi_s, x, v0, v);
            }
            prop_assert!(m.saturation().v0_max_cm_s.is_finite());
        }
    }

    /// The saturation is reported exactly where phi_e reaches phi_max: the largest valid a/r_p has
    /// phi_e < phi_max, the next double has phi_e >= phi_max, and contact() switches there.
    #[test]
    fn saturation_exactly_at_phi_max(ice: bool, phi_s in 0.2f64..0.74, c in log_uniform(0.5, 5.0)) {
        let m = ContactModel::new(&material(ice), phi_s).unwrap().with_c(c).unwrap();
        let sat = m.saturation();
        // phi_e(1) = phi_s (1 + 4 pi/(3C)) (stable Eq. 6 at x = 1): close packing first iff >= phi_max.
        let close = phi_s * (1.0 + 4.0 * PI / (3.0 * c)) >= PHI_MAX;
        prop_assert_eq!(sat.kind == SaturationKind::ClosePacking, close);
        let x = sat.a_over_rp_max;
        prop_assert!(m.phi_e(x).unwrap() < PHI_MAX);
        if close {
            let next = f64::from_bits(x.to_bits() + 1);
            // The next double is outside: phi_e >= phi_max up to the rounding of phi_s (1 + eps).
            prop_assert!(m.phi_e(next).unwrap() >= PHI_MAX * (1.0 - 2.0 * f64::EPSILON));
            let is_beyond = matches!(m.v0_cm_s(next), Err(ModelError::BeyondClosePacking { .. }));
            prop_assert!(is_beyond);
        } else {
            prop_assert_eq!(x, 1.0);
        }
        let below = m.contact(sat.v0_max_cm_s * (1.0 - 1e-9)).unwrap();
        let above = m.contact(sat.v0_max_cm_s * (1.0 + 1e-9)).unwrap();
        prop_assert!(!below.saturated && above.saturated);
        prop_assert!(below.a_over_rp <= x && above.a_over_rp == x);
        let is_saturated = matches!(m.a_over_rp(sat.v0_max_cm_s * 2.0), Err(ModelError::Saturated { .. }));
        prop_assert!(is_saturated);
    }
}

/// Regression (a proptest case from CI): close packing just below a/r_p = 1 (phi_s = 0.2538,
/// C = 2.184: a/r_p_max = 1 - 7.5e-10, d ln v0/d ln x ~ 1e16 there). The inverse at
/// v0_max (1 - 1e-9) used to creep by one double of ln x per Newton step (those doubles are
/// ~1e-25 apart, x's 1e-16) and gave up after 200; the root lies between the last two
/// doubles of x, so the answer is a/r_p_max itself, unsaturated.
#[test]
fn inverse_converges_where_ln_x_is_finer_than_x() {
    for ice in [true, false] {
        let m = ContactModel::new(&material(ice), 0.25380051933814274)
            .unwrap()
            .with_c(2.1843002666409297)
            .unwrap();
        let sat = m.saturation();
        assert_eq!(sat.kind, SaturationKind::ClosePacking);
        assert!(1.0 - sat.a_over_rp_max < 1e-9);
        let below = m.contact(sat.v0_max_cm_s * (1.0 - 1e-9)).unwrap();
        assert!(!below.saturated);
        assert_eq!(below.a_over_rp, sat.a_over_rp_max);
        // A target a few doubles of x further down is found to the double.
        let x = f64::from_bits(sat.a_over_rp_max.to_bits() - 8);
        let v0 = m.v0_cm_s(x).unwrap();
        assert_eq!(m.contact(v0).unwrap().a_over_rp, x);
    }
}

/// Beyond phi_max (1 - 1e-6) the round trip is limited by the problem's conditioning, not the
/// solver: |v0(x)/v0 - 1| <= 4 (d ln v0/d ln x) 2^-52 (one ulp of x, amplified by the slope).
#[test]
fn near_phi_max_round_trip_is_at_the_conditioning_limit() {
    let m = ContactModel::new(&Material::ice(), PHI_MAX * (1.0 - 1e-12)).unwrap();
    for lv in [-8.0, -4.0, 0.0, 2.0, 5.0] {
        let v0 = 10f64.powf(lv);
        let s = m.contact(v0).unwrap();
        if s.saturated {
            // Only beyond the largest v0 the doubles can represent below phi_max.
            assert!(v0 > m.saturation().v0_max_cm_s);
            continue;
        }
        let back = m.v0_cm_s(s.a_over_rp).unwrap();
        let bound = (4.0 * m.log_slope(s.a_over_rp).unwrap() * f64::EPSILON).max(1e-13);
        assert!(
            (back / v0 - 1.0).abs() <= bound,
            "v0 {v0}: {back} (bound {bound})"
        );
    }
}

/// The small-a/r_p limit, derived independently of the paper's Appendix D
/// (docs/contact-model.md §4): with x = a/r_p,
///   phi_e/phi_s - 1 = (pi/(2C)) x + O(x^3)   (from V_r = (pi/2) r_p^3 x^4 + O(x^6)),
///   u_e^-2 - u_s^-2 = 2 u_s^-3 (phi_e - phi_s)/phi_s^2 + ...,  u_s = (1 - phi_s/phi_max)/phi_s,
/// so v0^2 = (2 C E_roll/m0) x^3 (pi/(C phi_s)) u_s^-3 and
///   v0 = sqrt(2 pi E_roll/m0) phi_s (1 - phi_s/phi_max)^(-3/2) x^2   (no C!).
/// Expected: v0_model(x)/v0_limit(x) - 1 -> 0 linearly in x; and the relative error of the
/// power law (the library's) against the inverse -> 0 as v0 -> 0.
#[test]
fn small_a_over_rp_limit() {
    for mat in [Material::ice(), Material::silicate()] {
        let e_over_m0 = mat.rolling_energy_erg() / mat.monomer_mass_g();
        for phi_s in [1e-3, 0.1, 0.4, 0.7] {
            for c in [0.7, 1.5, 4.0] {
                let m = ContactModel::new(&mat, phi_s).unwrap().with_c(c).unwrap();
                let k = (2.0 * PI * e_over_m0).sqrt() * phi_s * (1.0 - phi_s / PHI_MAX).powf(-1.5);
                let mut last = f64::INFINITY;
                for x in [1e-3, 1e-5, 1e-7, 1e-9, 1e-12] {
                    let err = (m.v0_cm_s(x).unwrap() / (k * x * x) - 1.0).abs();
                    // Linear in x (tolerance: coefficient up to 10 / phi_max-distance), and shrinking.
                    assert!(
                        err <= 10.0 * x / (1.0 - phi_s / PHI_MAX) + 1e-13,
                        "{} phi {phi_s} C {c} x {x}: {err}",
                        mat.name
                    );
                    assert!(err <= last + 1e-14);
                    last = err;
                }
                let mut last = f64::INFINITY;
                for v0 in [1e-2, 1e-4, 1e-6, 1e-8] {
                    let x = m.contact(v0).unwrap().a_over_rp;
                    let err = (m.power_law_a_over_rp(v0).unwrap() / x - 1.0).abs();
                    assert!(err < last);
                    last = err;
                }
                assert!(
                    last < 1e-3,
                    "{} phi {phi_s} C {c}: power law error at 1e-8 cm/s: {last}",
                    mat.name
                );
                // The paper's printed law (Eq. D4) tends to (3/2)^(1/4) = 1.1067 times the limit.
                let x = m.contact(1e-8).unwrap().a_over_rp;
                let ratio = m.paper_power_law_a_over_rp(1e-8).unwrap() / x;
                assert!((ratio - 1.5f64.powf(0.25)).abs() < 2e-3, "{ratio}");
            }
        }
    }
}

/// The literal Eq. 6 agrees with the stable form where it has digits (x = 0.5, to 1e-12), and
/// loses them at small x (x = 1e-6: error > 1e-3), which is why it is not used.
#[test]
fn literal_eq6_agrees_where_it_can_and_fails_where_it_cannot() {
    let (phi_s, c) = (0.2, 1.5);
    let m = ContactModel::new(&Material::ice(), phi_s).unwrap();
    let literal = |x: f64| {
        let k = 2.0 * PI / (3.0 * c);
        (1.0 + 2.0 * k * x.powi(-3) - k * (2.0 * x.powi(-2) + 1.0) * (x.powi(-2) - 1.0).sqrt())
            * phi_s
    };
    assert!((literal(0.5) / m.phi_e(0.5).unwrap() - 1.0).abs() < 1e-12);
    let x = 1e-6;
    let exact_eps = PI / (2.0 * c) * x * (1.0 + x * x / 3.0); // series of the stable form
                                                              // phi_e/phi_s - 1 itself carries ~1e-16/eps = 1e-10 of rounding.
    assert!(((m.phi_e(x).unwrap() / phi_s - 1.0) / exact_eps - 1.0).abs() < 1e-9);
    assert!(((literal(x) / phi_s - 1.0) / exact_eps - 1.0).abs() > 1e-3);
}

/// Model 2's stable eps = (2 pi/(3 C_2)) (2 + s)/(1 + s) against the printed Eq. A3 at x = 0.5
/// (1e-12), and its a -> 0 limit phi_e = phi_s (1 + pi/C_2) (1e-12).
#[test]
fn model_2_matches_printed_eq_a3() {
    let (phi_s, c2) = (0.1, 7.1);
    let m = ContactModel::new(&Material::ice(), phi_s)
        .unwrap()
        .with_model(Model::Two)
        .unwrap();
    let x: f64 = 0.5;
    let s = (1.0 - x * x).sqrt();
    let d = 1.0 - s;
    let k = 2.0 * PI / (3.0 * c2);
    let printed = (1.0 + 2.0 * k / (x * x * d) - k / d * (2.0 / (x * x) + 1.0) * s) * phi_s;
    assert!((m.phi_e(x).unwrap() / printed - 1.0).abs() < 1e-12);
    assert!((m.phi_e(1e-9).unwrap() / (phi_s * (1.0 + PI / c2)) - 1.0).abs() < 1e-12);
    // phi_s above phi_max/(1 + pi/C_2) has no solution at all.
    assert!(matches!(
        ContactModel::new(&Material::ice(), 0.6)
            .unwrap()
            .with_model(Model::Two),
        Err(ModelError::Model2NoSolution { .. })
    ));
}

/// Bad inputs are errors that name the value and the allowed range (issue 5 'Bad input').
#[test]
fn bad_inputs_name_value_and_range() {
    let ice = Material::ice();
    for phi in [0.0, -0.1, PHI_MAX, 0.9, f64::NAN, f64::INFINITY] {
        let e = ContactModel::new(&ice, phi).unwrap_err().to_string();
        assert!(e.contains("phi_s") && e.contains("0.7404"), "{e}");
    }
    let m = ContactModel::new(&ice, 0.1).unwrap();
    for x in [0.0, -1.0, 1.5, f64::NAN] {
        let e = m.v0_cm_s(x).unwrap_err().to_string();
        assert!(e.contains("a_over_rp") && e.contains("(0, 1]"), "{e}");
    }
    for v in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = m.contact(v).unwrap_err().to_string();
        assert!(e.contains("v0_cm_s") && e.contains("> 0"), "{e}");
    }
    assert!(m.with_c(0.0).unwrap_err().to_string().contains("c = 0"));
}
