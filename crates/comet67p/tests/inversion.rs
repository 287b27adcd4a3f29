//! The inversion against the paper's Section 5 statements and its own limits.

use comet67p::{
    bounce_mass_g, bounce_radius_cm, summarise, CometError, CometParams, IceM0, Inversion,
    PebbleComposition,
};
use jkr_contact::Material;

fn inversion(c: PebbleComposition) -> Inversion {
    Inversion::new(&CometParams::default(), c).unwrap()
}

/// Paper `eq:phi_p` (from Eq. 21): phi_p > 0.50 (ice) and 0.27 (silicate), two digits.
/// Ours: 0.532 / (1.452055 * 0.740480) = 0.4948 and 0.532 / (2.65 * 0.740480) = 0.2711. The
/// ice value rounds to 0.49, not 0.50: the paper evidently rounded rho_0,ice+sil to 1.45 and
/// phi_max to 0.74 first (0.532 / (1.45 * 0.74) = 0.4958 -> 0.50); see docs/comet67p.md.
#[test]
fn phi_p_lower_bounds_match_the_paper() {
    let ice = inversion(PebbleComposition::Ice).phi_range();
    let sil = inversion(PebbleComposition::Silicate).phi_range();
    assert!((ice.phi_p_min - 0.50).abs() < 0.006, "{}", ice.phi_p_min);
    assert!((sil.phi_p_min - 0.27).abs() < 0.005, "{}", sil.phi_p_min);
    // The paper's own rounding reproduces its 0.50 exactly to two digits.
    assert_eq!((0.532f64 / (1.45 * 0.74) * 100.0).round(), 50.0);
    assert!((ice.phi_p_max - 0.7405).abs() < 1e-4 && ice.phi_p_cap == 0.7);
}

/// Paper `eq:67Pa_rp`: a/r_p = 0.002-0.02 (ice), 0.005-0.09 (silicate), one digit.
#[test]
fn a_over_rp_ranges_match_the_paper() {
    let s = summarise(&CometParams::default()).unwrap();
    let (ice, sil) = (&s.materials[0], &s.materials[1]);
    assert_eq!(ice.material, "ice");
    // Ours: ice 0.00218 - 0.0243, silicate 0.00487 - 0.0934.
    assert!(
        (ice.a_over_rp_min - 0.002).abs() < 0.0005,
        "{}",
        ice.a_over_rp_min
    );
    assert!(
        (ice.a_over_rp_max - 0.02).abs() < 0.005,
        "{}",
        ice.a_over_rp_max
    );
    assert!(
        (sil.a_over_rp_min - 0.005).abs() < 0.0005,
        "{}",
        sil.a_over_rp_min
    );
    assert!(
        (sil.a_over_rp_max - 0.09).abs() < 0.005,
        "{}",
        sil.a_over_rp_max
    );
}

/// a/r_p = sqrt(T_agg/T_p) with T_p ~ phi^1.8 falls as phi_p^-0.9: strictly decreasing, with
/// exactly that log slope. v0 rises with phi_p (the compressive strength wins).
#[test]
fn a_over_rp_decreases_and_v0_increases_with_phi_p() {
    for c in PebbleComposition::ALL {
        let inv = inversion(c);
        for t in [1.5, 100.0] {
            let rows = inv.table(t, 101).unwrap();
            for w in rows.windows(2) {
                assert!(w[1].a_over_rp < w[0].a_over_rp, "{c} {t}");
                assert!(w[1].v0_cm_s > w[0].v0_cm_s, "{c} {t}");
                let slope = (w[1].a_over_rp / w[0].a_over_rp).ln() / (w[1].phi_p / w[0].phi_p).ln();
                assert!((slope + 0.9).abs() < 1e-9, "{slope}");
            }
        }
    }
}

/// Every quantity stays finite and continuous as phi_p approaches the ends of its range.
#[test]
fn inversion_is_finite_towards_both_limits() {
    for c in PebbleComposition::ALL {
        let inv = inversion(c);
        let r = inv.phi_range();
        for t in [1.5, 100.0] {
            let lo = inv.evaluate(t, r.phi_p_min).unwrap();
            let hi = inv.evaluate(t, r.phi_p_cap).unwrap();
            for k in 3..=12 {
                let eps = 10f64.powi(-k);
                for (phi, end) in [(r.phi_p_min * (1.0 + eps), lo), (r.phi_p_cap - eps, hi)] {
                    let row = inv.evaluate(t, phi).unwrap();
                    for (v, e) in [
                        (row.a_over_rp, end.a_over_rp),
                        (row.v0_cm_s, end.v0_cm_s),
                        (row.p_comp_pa, end.p_comp_pa),
                        (row.p_cp_pa, end.p_cp_pa),
                        (row.r_bounce_um, end.r_bounce_um),
                    ] {
                        assert!(v.is_finite() && v > 0.0, "{c} {t} {phi}");
                        // Continuity: each quantity moves by at most ~1e3 eps relative.
                        assert!((v / e - 1.0).abs() < 1e3 * eps, "{c} {t} {phi}: {v} vs {e}");
                    }
                }
            }
        }
    }
    // Pushing the cap towards phi_max gives a clean contact-model error (phi_e would pass
    // phi_max), never a NaN.
    let near = CometParams {
        phi_p_cap: 0.7404,
        ..CometParams::default()
    };
    let inv = Inversion::new(&near, PebbleComposition::Ice).unwrap();
    match inv.evaluate(1.5, 0.7404) {
        Err(CometError::ContactModel(msg)) => assert!(msg.contains("phi_max"), "{msg}"),
        Ok(row) => assert!(row.v0_cm_s.is_finite()),
        Err(e) => panic!("{e}"),
    }
}

/// Paper Section 5.2: "v0 below ~10 cm/s ... as long as phi_p < 0.6". Ours: ice stays below
/// 10 cm/s up to phi_p = 0.63 for both T_agg; silicate at T_agg = 100 Pa reaches 10 cm/s at
/// phi_p = 0.49 and 20 cm/s at 0.59 (docs/comet67p.md), i.e. below ~10 within a factor 2.
#[test]
fn v0_is_of_order_ten_cm_s_or_less_below_phi_p_0_6() {
    let s = summarise(&CometParams::default()).unwrap();
    let ice = s.materials[0].phi_p_max_v0_below_threshold.unwrap();
    assert!(ice > 0.6, "{ice}");
    let sil = inversion(PebbleComposition::Silicate);
    for t in [1.5, 100.0] {
        assert!(sil.v0_cm_s(t, 0.6).unwrap() < 25.0);
    }
}

/// Paper Section 5.2: P_c ~ 100 Pa; for phi_p >~ 0.6 P_comp > P_c,p; at 100 Pa self-gravity
/// is negligible, at 1.5 Pa it is not (below phi_p ~ 0.6).
#[test]
fn self_gravity_statements_match_the_paper() {
    let s = summarise(&CometParams::default()).unwrap();
    // D = 4 km: (4/9) pi G rho^2 (2e5 cm)^2 = 1055.0 dyn/cm^2 = 105.5 Pa.
    assert!((s.p_c_pa - 105.5).abs() < 0.1, "{}", s.p_c_pa);
    for m in &s.materials {
        let low = &m.per_t_agg[0];
        let high = &m.per_t_agg[1];
        assert_eq!((low.t_agg_pa, high.t_agg_pa), (1.5, 100.0));
        let cross = low.phi_p_p_comp_equals_p_cp.unwrap();
        assert!(cross > 0.55 && cross < 0.62, "{} {cross}", m.material);
        assert_eq!(high.phi_p_p_comp_equals_p_cp, None, "{}", m.material);
    }
}

/// Paper Section 5.3 / Conclusions: ice pebbles r_bounce <= 130 um for phi_p >= 0.5 (our
/// largest, at phi_p = 0.4948 and T_agg = 1.5 Pa, is 138 um; at phi_p = 0.50 exactly 126 um).
/// The pure-ice m0 (docs/physics.md A8) lowers it by (1.452)^(2/9) = 1.086.
#[test]
fn bouncing_radius_of_ice_pebbles_is_about_130_um() {
    let s = summarise(&CometParams::default()).unwrap();
    let ice = &s.materials[0];
    assert!(
        (ice.r_bounce_max_um - 130.0).abs() < 13.0,
        "{}",
        ice.r_bounce_max_um
    );
    assert_eq!(ice.r_bounce_max_at_t_agg_pa, 1.5);
    assert_eq!(ice.r_bounce_max_at_phi_p, ice.phi_p_min);
    let inv = inversion(PebbleComposition::Ice);
    let at_half = inv.evaluate(1.5, 0.5).unwrap().r_bounce_um;
    assert!((at_half - 130.0).abs() < 6.5, "{at_half}");
    let pure = CometParams {
        ice_m0: IceM0::Pure,
        ..CometParams::default()
    };
    let pure_half = Inversion::new(&pure, PebbleComposition::Ice)
        .unwrap()
        .evaluate(1.5, 0.5)
        .unwrap()
        .r_bounce_um;
    let expected = (1.0f64 / (0.5 / 1.0 + 0.5 / 2.65)).powf(2.0 / 9.0);
    assert!((at_half / pure_half / expected - 1.0).abs() < 1e-9);
}

/// One row recomputed by hand from the formulas: ice, T_agg = 1.5 Pa, phi_p = 0.5.
/// T_p = 6e5 * 0.5^1.8 = 1.72305e5 Pa; a/r_p = sqrt(1.5 / 1.72305e5) = 2.95051e-3;
/// P_comp = 4.73741e5 Pa * (2 - 1.350474)^-3 = 4.73741e5 * 3.64941 = 1.72887e6 Pa;
/// P_c,p = 105.501 / 8.70551e-6 = 1.21189e7 Pa. v0 from the contact model; then
/// m_bounce = 2.4e-7 (17.2887)^-2.4 (v0/100)^(-4/3) and r = (3 m / (4 pi 1.452055 0.5))^(1/3).
#[test]
fn one_row_by_hand() {
    let row = inversion(PebbleComposition::Ice)
        .evaluate(1.5, 0.5)
        .unwrap();
    assert!(
        (row.a_over_rp / 2.95051e-3 - 1.0).abs() < 1e-5,
        "{}",
        row.a_over_rp
    );
    assert!(
        (row.p_comp_pa / 1.72887e6 - 1.0).abs() < 1e-4,
        "{}",
        row.p_comp_pa
    );
    assert!(
        (row.p_cp_pa / 1.21189e7 - 1.0).abs() < 1e-4,
        "{}",
        row.p_cp_pa
    );
    let m = bounce_mass_g(row.p_comp_pa * 10.0, row.v0_cm_s);
    let r_um = bounce_radius_cm(m, 1.0 / (0.5 / 1.0 + 0.5 / 2.65), 0.5) * 1e4;
    assert!((row.r_bounce_um / r_um - 1.0).abs() < 1e-12);
    // Low-velocity limit of Eq. 14 (a << r_p, phi_e ~ phi_s (1 + pi x / (2C))):
    // v0^2 ~ (2 C E_roll / m0) x^3 * 2 (pi x / (2 C)) phi_s^-1 (1/phi_s - 1/phi_max)^-3
    //      = (2 pi E_roll / m0) x^4 / phi_s (1/phi_s - 1/phi_max)^-3, with the ice+sil m0.
    let ice = Material::ice();
    let m0 = ice.monomer_mass_g() / ice.density_g_cm3 / (0.5 / 1.0 + 0.5 / 2.65);
    let x: f64 = 2.95051e-3;
    let u: f64 = 1.0 / 0.5 - 1.0 / (2f64.sqrt() * std::f64::consts::PI / 6.0);
    let v0_lin = (2.0 * std::f64::consts::PI * ice.rolling_energy_erg() / m0 * x.powi(4) / 0.5
        * u.powi(-3))
    .sqrt();
    // 0.0524 cm/s; the first-order expansion is good to ~x/(phi_s u) ~ 1%.
    assert!(
        (row.v0_cm_s / v0_lin - 1.0).abs() < 0.02,
        "{} {v0_lin}",
        row.v0_cm_s
    );
}

#[test]
fn bad_inputs_are_errors() {
    let inv = inversion(PebbleComposition::Ice);
    assert!(matches!(
        inv.table(0.0, 5),
        Err(CometError::OutOfRange { .. })
    ));
    assert!(matches!(
        inv.table(-1.0, 5),
        Err(CometError::OutOfRange { .. })
    ));
    assert!(matches!(
        inv.evaluate(1.5, 0.3),
        Err(CometError::PhiOutOfRange { .. })
    ));
    // Ice pebbles can reach at most 1.452 * 0.7405^2 = 0.7962 g/cm^3.
    let dense = CometParams {
        bulk_density_g_cm3: 0.80,
        ..CometParams::default()
    };
    assert!(matches!(
        Inversion::new(&dense, PebbleComposition::Ice),
        Err(CometError::BulkDensityTooHigh { .. })
    ));
    assert!(Inversion::new(&dense, PebbleComposition::Silicate).is_ok());
    assert!(matches!(
        summarise(&dense),
        Err(CometError::BulkDensityTooHigh { .. })
    ));
    // T_agg above the pebble's own strength would need a/r_p > 1.
    assert!(matches!(
        inv.evaluate(1e6, 0.5),
        Err(CometError::ContactWiderThanPebble { .. })
    ));
}

/// Paper Section 5.2: a larger r0 lowers T_p (~ 1/r0), so a/r_p ~ r0^(1/2) rises, but v0 is
/// insensitive to r0 at low velocities (v0 ~ (a/r_p)^2 r0^-1, since E_roll ~ r0 and m0 ~ r0^3).
/// P_comp ~ E_roll / r0^3 ~ r0^-2.
#[test]
fn monomer_radius_scalings_match_the_paper() {
    let big = CometParams {
        r0_cm: Some(4e-5),
        ..CometParams::default()
    };
    let small_inv = inversion(PebbleComposition::Ice);
    let big_inv = Inversion::new(&big, PebbleComposition::Ice).unwrap();
    let mut deviations = Vec::new();
    for t_agg in [1.5, 0.015] {
        let base = small_inv.evaluate(t_agg, 0.55).unwrap();
        let row = big_inv.evaluate(t_agg, 0.55).unwrap();
        assert!((row.a_over_rp / base.a_over_rp - 2.0).abs() < 1e-12);
        assert!((row.p_comp_pa / base.p_comp_pa - 1.0 / 16.0).abs() < 1e-12);
        deviations.push((row.v0_cm_s / base.v0_cm_s - 1.0).abs());
    }
    // Exact only for a << r_p: at a/r_p = 0.0027 -> 0.0055 the ratio is off by 0.8%, and the
    // deviation shrinks ~ linearly with a/r_p (10x smaller a/r_p at T_agg 100x smaller).
    assert!(deviations[0] < 0.02, "{deviations:?}");
    assert!(deviations[1] < 0.15 * deviations[0], "{deviations:?}");
}
