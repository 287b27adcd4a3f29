//! The inversion for one pebble composition: from (T_agg, phi_p) to a/r_p, v0, the pressures and
//! r_bounce (paper Section 5).

use serde::{Deserialize, Serialize};

use crate::bounce::{bounce_mass_g, bounce_radius_cm};
use crate::contact::{self, PebbleContact, PHI_MAX};
use crate::error::CometError;
use crate::gravity::{central_pressure_dyn_cm2, pebble_contact_pressure_dyn_cm2};
use crate::packing::PhiRange;
use crate::params::CometParams;
use crate::pebble::{Pebble, PebbleComposition};
use crate::roots::bisect;
use crate::tensile::{contact_ratio, pebble_tensile_strength_dyn_cm2};
use crate::units::{dyn_cm2_to_pa, pa_to_dyn_cm2, UM_PER_CM};

/// One point (T_agg, phi_p) of the inversion; the keys carry their units (pressures in SI Pa).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InversionRow {
    /// Microscopic filling factor of the pebbles.
    pub phi_p: f64,
    /// Contact radius over pebble radius, sqrt(T_agg / T_p) (Eq. 18).
    pub a_over_rp: f64,
    /// Collision velocity that makes that contact (contact model, Eq. 14, phi_s = phi_p).
    pub v0_cm_s: f64,
    /// Static compressive strength of the pebbles P_comp(phi_p) (Eq. 5), Pa.
    pub p_comp_pa: f64,
    /// Self-gravity pressure on a pebble contact P_c,p = P_c (r_p/a)^2, Pa.
    pub p_cp_pa: f64,
    /// Bouncing-limited pebble radius (Eqs. 25-26), um.
    pub r_bounce_um: f64,
}

/// The inversion of one comet for one pebble composition.
#[derive(Debug, Clone)]
pub struct Inversion {
    pebble: Pebble,
    range: PhiRange,
    p_c_dyn_cm2: f64,
    contact_c: Option<f64>,
}

impl Inversion {
    /// Validates `params`, resolves the composition and its phi_p range (Eq. 21) and the comet's
    /// central pressure (Eq. 24).
    pub fn new(params: &CometParams, composition: PebbleComposition) -> Result<Self, CometError> {
        params.validate()?;
        let pebble = Pebble::new(composition, params)?;
        let range = PhiRange::new(
            composition.name(),
            params.bulk_density_g_cm3,
            pebble.rho0_g_cm3,
            params.phi_p_cap,
        )?;
        Ok(Self {
            pebble,
            range,
            p_c_dyn_cm2: central_pressure_dyn_cm2(params.diameter_km, params.bulk_density_g_cm3),
            contact_c: params.contact_c,
        })
    }

    /// The resolved pebble composition.
    pub fn pebble(&self) -> &Pebble {
        &self.pebble
    }

    /// The phi_p range (Eq. 21 and the v0 cap).
    pub fn phi_range(&self) -> PhiRange {
        self.range
    }

    /// Central pressure of the comet (Pa), Eq. 24.
    pub fn central_pressure_pa(&self) -> f64 {
        dyn_cm2_to_pa(self.p_c_dyn_cm2)
    }

    fn check_t_agg(t_agg_pa: f64) -> Result<(), CometError> {
        if t_agg_pa.is_finite() && t_agg_pa > 0.0 {
            Ok(())
        } else {
            Err(CometError::OutOfRange {
                name: "t_agg_pa",
                value: t_agg_pa,
                allowed: "finite and > 0".into(),
            })
        }
    }

    fn check_phi(&self, phi_p: f64) -> Result<(), CometError> {
        if phi_p.is_finite() && self.range.contains(phi_p) {
            Ok(())
        } else {
            Err(CometError::PhiOutOfRange {
                composition: self.pebble.composition.name().into(),
                phi_p,
                min: self.range.phi_p_min,
                max: self.range.phi_p_cap,
            })
        }
    }

    /// a/r_p = sqrt(T_agg / T_p(phi_p)) (Eqs. 18-19), for any phi_p in (0, phi_max).
    fn a_over_rp_unchecked(&self, t_agg_pa: f64, phi_p: f64) -> Result<f64, CometError> {
        let t_p = pebble_tensile_strength_dyn_cm2(&self.pebble.monomer, phi_p);
        contact_ratio(pa_to_dyn_cm2(t_agg_pa), t_p, phi_p)
    }

    /// a/r_p at (T_agg, phi_p), phi_p range-checked.
    pub fn a_over_rp(&self, t_agg_pa: f64, phi_p: f64) -> Result<f64, CometError> {
        Self::check_t_agg(t_agg_pa)?;
        self.check_phi(phi_p)?;
        self.a_over_rp_unchecked(t_agg_pa, phi_p)
    }

    /// v0 (cm/s) at (T_agg, phi_p): the contact model with phi_s = phi_p at a/r_p (Eq. 14).
    pub fn v0_cm_s(&self, t_agg_pa: f64, phi_p: f64) -> Result<f64, CometError> {
        let x = self.a_over_rp(t_agg_pa, phi_p)?;
        PebbleContact::new(&self.pebble.monomer, phi_p, self.contact_c)?.v0_cm_s(x)
    }

    /// Every quantity at (T_agg, phi_p).
    pub fn evaluate(&self, t_agg_pa: f64, phi_p: f64) -> Result<InversionRow, CometError> {
        let a_over_rp = self.a_over_rp(t_agg_pa, phi_p)?;
        let v0 =
            PebbleContact::new(&self.pebble.monomer, phi_p, self.contact_c)?.v0_cm_s(a_over_rp)?;
        let p_comp = contact::compressive_strength_dyn_cm2(&self.pebble.monomer, phi_p)?;
        let p_cp = pebble_contact_pressure_dyn_cm2(self.p_c_dyn_cm2, a_over_rp);
        let m_bounce = bounce_mass_g(p_comp, v0);
        let r_bounce = bounce_radius_cm(m_bounce, self.pebble.bounce_rho0_g_cm3, phi_p);
        Ok(InversionRow {
            phi_p,
            a_over_rp,
            v0_cm_s: v0,
            p_comp_pa: dyn_cm2_to_pa(p_comp),
            p_cp_pa: dyn_cm2_to_pa(p_cp),
            r_bounce_um: r_bounce * UM_PER_CM,
        })
    }

    /// `points` rows evenly spaced over [phi_p_min, phi_p_cap], both ends included.
    pub fn table(&self, t_agg_pa: f64, points: usize) -> Result<Vec<InversionRow>, CometError> {
        Self::check_t_agg(t_agg_pa)?;
        if !(2..=contact_model::MAX_CURVE_POINTS).contains(&points) {
            return Err(CometError::OutOfRange {
                name: "points",
                value: points as f64,
                allowed: format!("in [2, {}]", contact_model::MAX_CURVE_POINTS),
            });
        }
        self.range
            .grid(points)
            .into_iter()
            .map(|phi| self.evaluate(t_agg_pa, phi))
            .collect()
    }

    /// The phi_p where the compressive strength P_comp equals the contact pressure P_c,p
    /// (found by bisection on ln P_comp - ln P_c,p, which rises strictly with phi_p because
    /// d ln P_comp / d ln phi = 3 / (1 - phi/phi_max) > 1.8 = d ln P_c,p / d ln phi).
    /// Searched over the whole allowed interval [phi_p_min, phi_max) (no v0 is involved, so
    /// the cap does not apply). `None`: P_comp > P_c,p at every allowed phi_p (self-gravity
    /// negligible throughout).
    pub fn p_comp_crossing_phi_p(&self, t_agg_pa: f64) -> Result<Option<f64>, CometError> {
        Self::check_t_agg(t_agg_pa)?;
        let g = |phi: f64| -> Result<f64, CometError> {
            let x = self.a_over_rp_unchecked(t_agg_pa, phi)?;
            let p_comp = contact::compressive_strength_dyn_cm2(&self.pebble.monomer, phi)?;
            Ok(p_comp.ln() - pebble_contact_pressure_dyn_cm2(self.p_c_dyn_cm2, x).ln())
        };
        let hi = PHI_MAX * (1.0 - 1e-9);
        bisect(g, self.range.phi_p_min, hi, 1e-12)
    }

    /// The largest phi_p in [phi_p_min, phi_p_cap] with v0 < `threshold_cm_s`: the cap itself when
    /// v0 stays below the threshold everywhere, `None` when it is above it everywhere. A grid
    /// scan from the cap down finds the highest crossing, which bisection then refines.
    pub fn largest_phi_p_below_v0(
        &self,
        t_agg_pa: f64,
        threshold_cm_s: f64,
    ) -> Result<Option<f64>, CometError> {
        let f = |phi: f64| -> Result<f64, CometError> {
            Ok(self.v0_cm_s(t_agg_pa, phi)?.ln() - threshold_cm_s.ln())
        };
        let grid = self.range.grid(65);
        let mut upper = self.range.phi_p_cap;
        if f(upper)? < 0.0 {
            return Ok(Some(upper));
        }
        for &lower in grid.iter().rev().skip(1) {
            if f(lower)? < 0.0 {
                return bisect(f, lower, upper, 1e-12);
            }
            upper = lower;
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ice() -> Inversion {
        Inversion::new(&CometParams::default(), PebbleComposition::Ice).unwrap()
    }

    #[test]
    fn evaluate_by_hand_for_silicate() {
        let inv = Inversion::new(&CometParams::default(), PebbleComposition::Silicate).unwrap();
        let row = inv.evaluate(100.0, 0.4).unwrap();
        // T_p = 6e5 Pa * 0.2 * 0.4^1.8 = 1.2e5 * 0.192180 = 2.30616e4 Pa;
        // a/r_p = sqrt(100 / 2.30616e4) = 0.0658499.
        assert!(
            (row.a_over_rp / 0.0658499 - 1.0).abs() < 1e-5,
            "{}",
            row.a_over_rp
        );
        // P_comp = E_roll / r0^3 (1/0.4 - 1/0.740480)^-3 = 2.36871e5 Pa * 1.149522^-3
        // = 2.36871e5 * 0.658330 = 1.55940e5 Pa (docs/physics.md 3.3 table: 1.56e5).
        assert!(
            (row.p_comp_pa / 1.5594e5 - 1.0).abs() < 1e-4,
            "{}",
            row.p_comp_pa
        );
        // P_c,p = P_c / (a/r_p)^2 = 105.501 Pa / 4.33621e-3 = 2.43302e4 Pa.
        assert!(
            (row.p_cp_pa / 2.43302e4 - 1.0).abs() < 1e-4,
            "{}",
            row.p_cp_pa
        );
        assert!(row.v0_cm_s.is_finite() && row.v0_cm_s > 0.0);
        assert!(row.r_bounce_um.is_finite() && row.r_bounce_um > 0.0);
    }

    #[test]
    fn bad_points_are_errors() {
        let inv = ice();
        assert!(matches!(
            inv.evaluate(0.0, 0.6),
            Err(CometError::OutOfRange { .. })
        ));
        assert!(matches!(
            inv.evaluate(-2.0, 0.6),
            Err(CometError::OutOfRange { .. })
        ));
        assert!(matches!(
            inv.evaluate(1.5, 0.45),
            Err(CometError::PhiOutOfRange { .. })
        ));
        assert!(matches!(
            inv.evaluate(1.5, 0.72),
            Err(CometError::PhiOutOfRange { .. })
        ));
        assert!(matches!(
            inv.evaluate(1.5, f64::NAN),
            Err(CometError::PhiOutOfRange { .. })
        ));
        assert!(inv.table(1.5, 1).is_err());
    }

    #[test]
    fn crossing_is_a_root_of_p_comp_minus_p_cp() {
        let inv = ice();
        let phi = inv
            .p_comp_crossing_phi_p(1.5)
            .unwrap()
            .expect("ice crosses at 1.5 Pa");
        let x = inv.a_over_rp_unchecked(1.5, phi).unwrap();
        let p_comp = contact::compressive_strength_dyn_cm2(&inv.pebble.monomer, phi).unwrap();
        let p_cp = pebble_contact_pressure_dyn_cm2(inv.p_c_dyn_cm2, x);
        assert!((p_comp / p_cp - 1.0).abs() < 1e-9);
    }

    #[test]
    fn v0_threshold_crossing_is_where_v0_equals_the_threshold() {
        let inv = ice();
        let v0_cap = inv.v0_cm_s(100.0, 0.7).unwrap();
        let v0_min = inv.v0_cm_s(100.0, inv.phi_range().phi_p_min).unwrap();
        assert!(v0_min < v0_cap);
        let thr = (v0_min * v0_cap).sqrt();
        let phi = inv.largest_phi_p_below_v0(100.0, thr).unwrap().unwrap();
        assert!((inv.v0_cm_s(100.0, phi).unwrap() / thr - 1.0).abs() < 1e-8);
        assert_eq!(
            inv.largest_phi_p_below_v0(100.0, 2.0 * v0_cap).unwrap(),
            Some(0.7)
        );
        assert_eq!(
            inv.largest_phi_p_below_v0(100.0, 0.5 * v0_min).unwrap(),
            None
        );
    }
}
