//! The microscopic filling factor allowed by the bulk density (paper Section 5.1, Eq. 21).

use serde::Serialize;

use crate::contact::PHI_MAX;
use crate::error::CometError;

/// The phi_p interval of one composition.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhiRange {
    /// Lower bound rho_bulk / (rho_0 phi_max): the pebbles themselves closest-packed
    /// (phi_agg = phi_max), paper Eq. 21 `eq:phi_pebble`.
    pub phi_p_min: f64,
    /// Upper bound of Eq. 21: closest-packed monomers, phi_max = sqrt(2) pi / 6.
    pub phi_p_max: f64,
    /// Upper end of the evaluated range: v0 is only evaluated for phi_p <= phi_p_cap (< phi_max)
    /// because it diverges as phi_p -> phi_max (paper: 0.7).
    pub phi_p_cap: f64,
}

impl PhiRange {
    /// Eq. 21: rho_bulk / (rho_0 phi_max) < phi_p < phi_max, i.e. phi_bulk = rho_bulk / rho_0 =
    /// phi_p phi_agg with phi_agg <= phi_max.
    ///
    /// The interval is empty when rho_bulk >= rho_0 phi_max^2 (closest-packed pebbles of
    /// closest-packed monomers are the densest body possible): [`CometError::BulkDensityTooHigh`].
    /// When it is non-empty but starts at or above the cap, no v0 can be evaluated:
    /// [`CometError::EmptyRange`].
    pub fn new(
        composition: &str,
        rho_bulk_g_cm3: f64,
        rho0_g_cm3: f64,
        phi_p_cap: f64,
    ) -> Result<Self, CometError> {
        let limit = rho0_g_cm3 * PHI_MAX * PHI_MAX;
        if rho_bulk_g_cm3 >= limit {
            return Err(CometError::BulkDensityTooHigh {
                composition: composition.to_string(),
                rho_bulk_g_cm3,
                rho0_g_cm3,
                limit_g_cm3: limit,
            });
        }
        let phi_p_min = rho_bulk_g_cm3 / (rho0_g_cm3 * PHI_MAX);
        if phi_p_min >= phi_p_cap {
            return Err(CometError::EmptyRange {
                composition: composition.to_string(),
                phi_p_min,
                phi_p_cap,
            });
        }
        Ok(Self {
            phi_p_min,
            phi_p_max: PHI_MAX,
            phi_p_cap,
        })
    }

    /// Whether `phi_p` lies in the evaluated interval [phi_p_min, phi_p_cap]. The lower end is
    /// included as the limiting case of Eq. 21's strict inequality (every quantity is finite
    /// there).
    pub fn contains(&self, phi_p: f64) -> bool {
        phi_p >= self.phi_p_min && phi_p <= self.phi_p_cap
    }

    /// `points` values evenly spaced over [phi_p_min, phi_p_cap], both ends included.
    pub fn grid(&self, points: usize) -> Vec<f64> {
        match points {
            0 => Vec::new(),
            1 => vec![self.phi_p_min],
            n => (0..n)
                .map(|i| {
                    if i == n - 1 {
                        self.phi_p_cap
                    } else {
                        let t = i as f64 / (n - 1) as f64;
                        self.phi_p_min + t * (self.phi_p_cap - self.phi_p_min)
                    }
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lower_bounds_by_hand() {
        // phi_max = sqrt(2) pi / 6 = 0.740480. Ice: 0.532 / (1.452055 * 0.740480) = 0.532 / 1.075218
        // = 0.494783. Silicate: 0.532 / (2.65 * 0.740480) = 0.532 / 1.962273 = 0.271114.
        let ice = PhiRange::new("ice", 0.532, 1.0 / (0.5 / 1.0 + 0.5 / 2.65), 0.7).unwrap();
        assert!((ice.phi_p_min - 0.494783).abs() < 1e-6, "{}", ice.phi_p_min);
        let sil = PhiRange::new("silicate", 0.532, 2.65, 0.7).unwrap();
        assert!((sil.phi_p_min - 0.271114).abs() < 1e-6, "{}", sil.phi_p_min);
        assert!((sil.phi_p_max - 0.740480).abs() < 1e-6);
    }

    #[test]
    fn too_dense_and_empty_ranges_are_errors() {
        // rho_0 phi_max^2 = 2.65 * 0.548311 = 1.453025 g/cm^3 for silicate.
        let e = PhiRange::new("silicate", 1.46, 2.65, 0.7).unwrap_err();
        match e {
            CometError::BulkDensityTooHigh { limit_g_cm3, .. } => {
                assert!((limit_g_cm3 - 1.45302).abs() < 1e-5)
            }
            other => panic!("{other}"),
        }
        // Allowed by Eq. 21 (phi_p_min = 1.40 / 1.962 = 0.7135 < phi_max) but above the 0.7 cap.
        assert!(matches!(
            PhiRange::new("silicate", 1.40, 2.65, 0.7),
            Err(CometError::EmptyRange { .. })
        ));
    }

    #[test]
    fn grid_includes_both_ends() {
        let r = PhiRange::new("silicate", 0.532, 2.65, 0.7).unwrap();
        let g = r.grid(5);
        assert_eq!(g.len(), 5);
        assert_eq!(g[0], r.phi_p_min);
        assert_eq!(g[4], 0.7);
        assert!(g.iter().all(|&p| r.contains(p)));
        assert!(!r.contains(0.71) && !r.contains(0.2));
    }
}
