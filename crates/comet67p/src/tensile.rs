//! Contact radius from tensile strengths (paper Section 5.1, Eqs. 18-19).

use jkr_contact::Material;

use crate::error::CometError;
use crate::units::pa_to_dyn_cm2;

/// Tensile strength T_p (dyn cm^-2) of a dust aggregate of `monomer` monomers at filling factor
/// `phi_p` (Tatsuuma et al. 2019; paper Eq. 19 `eq:tensiledustagg`):
/// T_p = 6e5 Pa (gamma / 100 mJ m^-2) (r0 / 0.1 um)^-1 phi_p^1.8.
/// (gamma in erg cm^-2 = mJ m^-2; 0.1 um = 1e-5 cm.)
pub fn pebble_tensile_strength_dyn_cm2(monomer: &Material, phi_p: f64) -> f64 {
    pa_to_dyn_cm2(6e5)
        * (monomer.surface_energy_erg_cm2 / 100.0)
        * (monomer.r0_cm / 1e-5).recip()
        * phi_p.powf(1.8)
}

/// Contact-to-pebble radius ratio a/r_p = sqrt(T_agg / T_p) (paper Eq. 18 `eq:a_rp_Tagg_Tp`,
/// from T_agg pi r_p^2 = T_p pi a^2). Errors for T_agg <= 0 and for a/r_p >= 1.
pub fn contact_ratio(t_agg_dyn_cm2: f64, t_p_dyn_cm2: f64, phi_p: f64) -> Result<f64, CometError> {
    if !(t_agg_dyn_cm2.is_finite() && t_agg_dyn_cm2 > 0.0) {
        return Err(CometError::OutOfRange {
            name: "t_agg_pa",
            value: crate::units::dyn_cm2_to_pa(t_agg_dyn_cm2),
            allowed: "finite and > 0".into(),
        });
    }
    let ratio = (t_agg_dyn_cm2 / t_p_dyn_cm2).sqrt();
    if ratio.is_finite() && ratio < 1.0 {
        Ok(ratio)
    } else {
        Err(CometError::ContactWiderThanPebble {
            t_agg_pa: crate::units::dyn_cm2_to_pa(t_agg_dyn_cm2),
            t_p_pa: crate::units::dyn_cm2_to_pa(t_p_dyn_cm2),
            phi_p,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tensile_strength_of_ice_and_silicate_by_hand() {
        // Ice, gamma = 100, r0 = 0.1 um, phi = 0.5: 6e5 Pa * 0.5^1.8 = 6e5 * 0.287175 = 1.72305e5 Pa
        // = 1.72305e6 dyn/cm^2.
        let t = pebble_tensile_strength_dyn_cm2(&Material::ice(), 0.5);
        assert!((t / 1.72305e6 - 1.0).abs() < 1e-5, "{t}");
        // Silicate, gamma = 20: factor 0.2 -> 3.44610e5 dyn/cm^2.
        let t = pebble_tensile_strength_dyn_cm2(&Material::silicate(), 0.5);
        assert!((t / 3.44610e5 - 1.0).abs() < 1e-5, "{t}");
        // Doubling r0 halves T_p.
        let mut big = Material::ice();
        big.r0_cm = 2e-5;
        let ratio = pebble_tensile_strength_dyn_cm2(&big, 0.3)
            / pebble_tensile_strength_dyn_cm2(&Material::ice(), 0.3);
        assert!((ratio - 0.5).abs() < 1e-14);
    }

    #[test]
    fn contact_ratio_by_hand_and_bad_input() {
        // T_agg = 100 Pa over T_p = 1.72305e5 Pa: sqrt(5.80366e-4) = 0.0240908.
        let x = contact_ratio(1e3, 1.72305e6, 0.5).unwrap();
        assert!((x / 0.0240908 - 1.0).abs() < 1e-5, "{x}");
        assert!(matches!(
            contact_ratio(0.0, 1e6, 0.5),
            Err(CometError::OutOfRange { .. })
        ));
        assert!(matches!(
            contact_ratio(-1.0, 1e6, 0.5),
            Err(CometError::OutOfRange { .. })
        ));
        assert!(matches!(
            contact_ratio(2e6, 1e6, 0.5),
            Err(CometError::ContactWiderThanPebble { .. })
        ));
    }
}
