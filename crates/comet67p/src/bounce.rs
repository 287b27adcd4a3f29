//! The bouncing-limited pebble size (Oshiro et al. 2025; paper Section 5.3, Eqs. 25-26).

use std::f64::consts::PI;

use crate::units::pa_to_dyn_cm2;

/// Threshold mass for bouncing (g), paper Eq. 25 `eq:m_bounce` (O25 Eqs. 11 and 17):
/// m_bounce = 2.4e-7 g (P_comp / 1e5 Pa)^-2.4 (v0 / 100 cm s^-1)^(-4/3).
pub fn bounce_mass_g(p_comp_dyn_cm2: f64, v0_cm_s: f64) -> f64 {
    2.4e-7 * (p_comp_dyn_cm2 / pa_to_dyn_cm2(1e5)).powf(-2.4) * (v0_cm_s / 100.0).powf(-4.0 / 3.0)
}

/// Radius (cm) of a pebble of mass `m_g` made of monomers of density `rho0_g_cm3` at filling
/// factor `phi_p`: r = (3 m / (4 pi rho_0 phi_p))^(1/3), paper Eq. 26.
pub fn bounce_radius_cm(m_g: f64, rho0_g_cm3: f64, phi_p: f64) -> f64 {
    (3.0 * m_g / (4.0 * PI * rho0_g_cm3 * phi_p)).cbrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounce_mass_by_hand() {
        // At P_comp = 1e5 Pa = 1e6 dyn/cm^2 and v0 = 100 cm/s both factors are 1: 2.4e-7 g.
        assert!((bounce_mass_g(1e6, 100.0) / 2.4e-7 - 1.0).abs() < 1e-12);
        // P_comp 10x: 10^-2.4 = 3.98107e-3; v0 / 8: 8^(4/3) = 16.
        let m = bounce_mass_g(1e7, 12.5);
        assert!((m / (2.4e-7 * 3.98107e-3 * 16.0) - 1.0).abs() < 1e-5, "{m}");
    }

    #[test]
    fn bounce_radius_by_hand() {
        // m = (4/3) pi * 1.0 * 0.5 * (0.01 cm)^3 = 2.094395e-6 g -> r = 0.01 cm.
        let r = bounce_radius_cm(2.094395e-6, 1.0, 0.5);
        assert!((r / 0.01 - 1.0).abs() < 1e-6, "{r}");
    }
}
