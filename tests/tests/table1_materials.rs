//! Paper Table 1 (material parameters) and the constants every crate derives from it.
//!
//! Expected values are the paper's Table 1, converted to CGS by hand:
//! 1 um = 1e-4 cm, 1 mJ m^-2 = 1 erg cm^-2, 1 GPa = 1e10 dyn cm^-2, 1 Angstrom = 1e-8 cm.

use contact_model::{compressive_strength_dyn_cm2, PHI_MAX};
use jkr_contact::Material;

#[test]
fn presets_are_table_1_in_cgs() {
    // (material, r0 cm, rho g/cm^3, gamma erg/cm^2, nu, E dyn/cm^2, xi_crit cm): paper Table 1.
    let table = [
        (Material::ice(), 0.1e-4, 1.0, 100.0, 0.25, 7.0e10, 8.0e-8),
        (
            Material::silicate(),
            0.1e-4,
            2.65,
            20.0,
            0.17,
            54.0e10,
            20.0e-8,
        ),
    ];
    for (m, r0, rho, gamma, nu, e, xi) in table {
        // Exact decimal conversions, so a relative 1e-15 covers the rounding of the literals.
        let close = |a: f64, b: f64| ((a - b) / b).abs() < 1e-15;
        assert!(close(m.r0_cm, r0), "{} r0", m.name);
        assert!(close(m.density_g_cm3, rho), "{} rho", m.name);
        assert!(close(m.surface_energy_erg_cm2, gamma), "{} gamma", m.name);
        assert!(close(m.poisson_ratio, nu), "{} nu", m.name);
        assert!(close(m.young_modulus_dyn_cm2, e), "{} E", m.name);
        assert!(close(m.xi_crit_cm, xi), "{} xi_crit", m.name);
    }
}

/// Paper Eq. 1 (E_roll = 6 pi^2 gamma r0 xi_crit) is the same number in jkr-contact's constants
/// and in contact-model's compressive strength (Eq. 5), whose phi -> 0 limit is
/// (E_roll / r0^3) phi^3 (Kataoka et al. 2013; docs/physics.md §3.3): one source of truth.
#[test]
fn rolling_energy_is_shared_by_engine_and_model() {
    for m in [Material::ice(), Material::silicate()] {
        let c = m.constants().unwrap();
        let by_hand =
            6.0 * std::f64::consts::PI.powi(2) * m.surface_energy_erg_cm2 * m.r0_cm * m.xi_crit_cm;
        assert!(((c.e_roll_erg - by_hand) / by_hand).abs() < 1e-15);

        // (1/phi - 1/phi_max)^-3 = phi^3 (1 - phi/phi_max)^-3, so at phi = 1e-6 the K13 law
        // holds to 3 phi/phi_max ~ 4e-6 relative.
        let phi = 1e-6;
        let p = compressive_strength_dyn_cm2(&m, phi).unwrap();
        let k13 = c.e_roll_erg / m.r0_cm.powi(3) * phi.powi(3);
        assert!(((p - k13) / k13).abs() < 5.0 * phi / PHI_MAX, "{}", m.name);
    }
}
