//! Self-gravity of the comet (paper Section 5.2, Eq. 24 and `eq:P_c,p`).

use std::f64::consts::PI;

use crate::units::CM_PER_KM;

/// Newtonian constant of gravitation G (cm^3 g^-1 s^-2), CODATA 2018.
pub const G_CGS: f64 = 6.674_30e-8;

/// Mass M = (4/3) pi (D/2)^3 rho_bulk (g) of a homogeneous sphere of diameter D.
pub fn comet_mass_g(diameter_km: f64, rho_bulk_g_cm3: f64) -> f64 {
    let r_cm = 0.5 * diameter_km * CM_PER_KM;
    4.0 / 3.0 * PI * r_cm.powi(3) * rho_bulk_g_cm3
}

/// Central pressure P_c = G (M/2)^2 / (pi (D/2)^4) (dyn cm^-2), paper Eq. 24: the weight of one
/// hemisphere pulled by the other over the mid-plane area, in the paper's "simple calculation".
/// Algebraically P_c = (4/9) pi G rho_bulk^2 (D/2)^2.
pub fn central_pressure_dyn_cm2(diameter_km: f64, rho_bulk_g_cm3: f64) -> f64 {
    let r_cm = 0.5 * diameter_km * CM_PER_KM;
    let half_mass = 0.5 * comet_mass_g(diameter_km, rho_bulk_g_cm3);
    G_CGS * half_mass * half_mass / (PI * r_cm.powi(4))
}

/// The diameter (km) for which Eq. 24 gives the central pressure `p_c_dyn_cm2`:
/// D = 2 sqrt(P_c / ((4/9) pi G rho_bulk^2)).
pub fn diameter_for_central_pressure_km(p_c_dyn_cm2: f64, rho_bulk_g_cm3: f64) -> f64 {
    let r_cm = (p_c_dyn_cm2 / (4.0 / 9.0 * PI * G_CGS * rho_bulk_g_cm3 * rho_bulk_g_cm3)).sqrt();
    2.0 * r_cm / CM_PER_KM
}

/// Pressure on one pebble's contact, P_c,p = P_c (r_p/a)^2 (paper `eq:P_c,p`): the central
/// pressure concentrated on the contact area.
pub fn pebble_contact_pressure_dyn_cm2(p_c_dyn_cm2: f64, a_over_rp: f64) -> f64 {
    p_c_dyn_cm2 / (a_over_rp * a_over_rp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn central_pressure_by_hand() {
        // D = 4 km, rho = 0.532: (4/9) pi G rho^2 R^2 = 1.396263 * 6.6743e-8 * 0.283024 * 4e10
        // = 1055.0 dyn/cm^2 = 105.5 Pa.
        let p = central_pressure_dyn_cm2(4.0, 0.532);
        assert!((p / 1055.0 - 1.0).abs() < 1e-3, "{p}");
        // Closed form and the literal Eq. 24 agree.
        let closed = 4.0 / 9.0 * PI * G_CGS * 0.532f64.powi(2) * 2e5f64.powi(2);
        assert!((p / closed - 1.0).abs() < 1e-12);
        // M = (4/3) pi (2e5)^3 * 0.532 = 1.7828e16 g.
        assert!((comet_mass_g(4.0, 0.532) / 1.7828e16 - 1.0).abs() < 1e-4);
    }

    #[test]
    fn diameter_inverts_central_pressure() {
        // 100 Pa = 1000 dyn/cm^2 needs R = sqrt(1000 / 2.63744e-8) = 1.9472e5 cm, D = 3.894 km.
        let d = diameter_for_central_pressure_km(1000.0, 0.532);
        assert!((d - 3.894).abs() < 2e-3, "{d}");
        assert!((central_pressure_dyn_cm2(d, 0.532) / 1000.0 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn contact_pressure_by_hand() {
        // P_c = 1000 dyn/cm^2 on a/r_p = 0.01: 1000 / 1e-4 = 1e7 dyn/cm^2.
        assert!((pebble_contact_pressure_dyn_cm2(1000.0, 0.01) / 1e7 - 1.0).abs() < 1e-12);
    }
}
