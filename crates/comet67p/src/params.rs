//! Comet inputs and model choices, with the paper's 67P values as defaults (paper Section 5).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::CometError;

/// Which material density goes into the monomer mass m0 of an *ice* pebble in the contact model
/// (v0 from a/r_p, paper Eq. 14). docs/physics.md Ambiguity A8.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum IceM0 {
    /// m0 with the silicate-core / ice-mantle mix density rho_0,ice+sil (default; reproduces the
    /// paper's 130 um).
    #[default]
    Mix,
    /// m0 with the pure-ice preset density (1.0 g/cm^3).
    Pure,
}

/// Which material density converts m_bounce to r_bounce (paper Eq. 26).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum BounceDensity {
    /// Each composition's own monomer density: rho_0,ice+sil for ice pebbles, the silicate
    /// density for silicate pebbles (default; a pebble's mass is its own volume times its own
    /// density).
    #[default]
    Own,
    /// rho_0,ice+sil for both compositions, as Eq. 26 is literally written.
    IceSilMix,
}

/// All inputs of the inversion. Serde with per-field defaults, so a params JSON file only needs
/// the fields that differ from 67P (e.g. `{"name": "9P", "bulk_density_g_cm3": 0.45}`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CometParams {
    /// Name used in outputs.
    pub name: String,
    /// Lower end of the comet's tensile-strength range T_agg (Pa). Paper: 1.5 Pa.
    pub t_agg_min_pa: f64,
    /// Upper end of the comet's tensile-strength range T_agg (Pa). Paper: 100 Pa.
    pub t_agg_max_pa: f64,
    /// Bulk density rho_bulk (g cm^-3). Paper: 0.532 (Jorda et al. 2016).
    pub bulk_density_g_cm3: f64,
    /// Diameter D of the comet used in the central pressure (km). The paper gives no number;
    /// 4.0 km reproduces its "P_c ~ 100 Pa" (see docs/comet67p.md).
    pub diameter_km: f64,
    /// Mantle monomer material of ice pebbles: a preset name or a material JSON file.
    pub ice_material: String,
    /// Monomer material of silicate pebbles, which is also the core of ice-pebble monomers.
    pub silicate_material: String,
    /// Mass fraction of the ice mantle in an ice-pebble monomer (paper: equal masses, 0.5).
    pub ice_mass_fraction: f64,
    /// Monomer radius r0 for both compositions (cm); `None` keeps the materials' own r0
    /// (paper: 0.1 um = 1e-5 cm).
    pub r0_cm: Option<f64>,
    /// Density in m0 for ice pebbles (docs/physics.md A8).
    pub ice_m0: IceM0,
    /// Density converting m_bounce to r_bounce (paper Eq. 26).
    pub bounce_density: BounceDensity,
    /// v0 is evaluated only for phi_p <= this cap, since v0 diverges as phi_p -> phi_max
    /// (paper: 0.7).
    pub phi_p_cap: f64,
    /// Constant C of the contact model; `None` uses the contact model's own fiducial value
    /// (paper: C = 1.5).
    pub contact_c: Option<f64>,
    /// The velocity the summary compares v0 with (cm s^-1). Paper: "below ~10 cm/s".
    pub v0_threshold_cm_s: f64,
}

impl Default for CometParams {
    fn default() -> Self {
        Self {
            name: "67P".into(),
            t_agg_min_pa: 1.5,
            t_agg_max_pa: 100.0,
            bulk_density_g_cm3: 0.532,
            diameter_km: 4.0,
            ice_material: "ice".into(),
            silicate_material: "silicate".into(),
            ice_mass_fraction: 0.5,
            r0_cm: None,
            ice_m0: IceM0::Mix,
            bounce_density: BounceDensity::Own,
            phi_p_cap: 0.7,
            contact_c: None,
            v0_threshold_cm_s: 10.0,
        }
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), CometError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(CometError::OutOfRange {
            name,
            value,
            allowed: "finite and > 0".into(),
        })
    }
}

impl CometParams {
    /// Loads params from a JSON file (missing fields take the 67P defaults) and validates them.
    pub fn from_json_file(path: &Path) -> Result<Self, CometError> {
        let text = std::fs::read_to_string(path).map_err(|source| CometError::ParamsIo {
            path: path.display().to_string(),
            source,
        })?;
        let p: CometParams =
            serde_json::from_str(&text).map_err(|source| CometError::ParamsJson {
                path: path.display().to_string(),
                source,
            })?;
        p.validate()?;
        Ok(p)
    }

    /// Checks every scalar parameter (materials are checked when they are loaded).
    pub fn validate(&self) -> Result<(), CometError> {
        positive("t_agg_min_pa", self.t_agg_min_pa)?;
        positive("t_agg_max_pa", self.t_agg_max_pa)?;
        if self.t_agg_max_pa < self.t_agg_min_pa {
            return Err(CometError::OutOfRange {
                name: "t_agg_max_pa",
                value: self.t_agg_max_pa,
                allowed: format!(">= t_agg_min_pa = {}", self.t_agg_min_pa),
            });
        }
        positive("bulk_density_g_cm3", self.bulk_density_g_cm3)?;
        positive("diameter_km", self.diameter_km)?;
        let f = self.ice_mass_fraction;
        if !(f.is_finite() && (0.0..=1.0).contains(&f)) {
            return Err(CometError::OutOfRange {
                name: "ice_mass_fraction",
                value: f,
                allowed: "[0, 1]".into(),
            });
        }
        if let Some(r0) = self.r0_cm {
            positive("r0_cm", r0)?;
        }
        let phi_max = crate::contact::PHI_MAX;
        if !(self.phi_p_cap.is_finite() && self.phi_p_cap > 0.0 && self.phi_p_cap < phi_max) {
            return Err(CometError::OutOfRange {
                name: "phi_p_cap",
                value: self.phi_p_cap,
                allowed: format!("(0, phi_max = {phi_max:.4}) (v0 diverges at phi_max)"),
            });
        }
        if let Some(c) = self.contact_c {
            positive("contact_c", c)?;
        }
        positive("v0_threshold_cm_s", self.v0_threshold_cm_s)?;
        Ok(())
    }

    /// The two ends of the T_agg range, in the order the paper plots them (solid, dashed).
    pub fn t_agg_range_pa(&self) -> [f64; 2] {
        [self.t_agg_min_pa, self.t_agg_max_pa]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_67p_values_and_valid() {
        let p = CometParams::default();
        p.validate().unwrap();
        // paper Section 5: T_agg = 1.5-100 Pa, rho_bulk = 0.532 g/cm^3, phi_p <= 0.7.
        assert_eq!(p.t_agg_range_pa(), [1.5, 100.0]);
        assert_eq!(p.bulk_density_g_cm3, 0.532);
        assert_eq!(p.phi_p_cap, 0.7);
    }

    #[test]
    fn partial_json_overrides_only_its_fields() {
        let p: CometParams =
            serde_json::from_str(r#"{"name": "other", "bulk_density_g_cm3": 0.4}"#).unwrap();
        assert_eq!(p.name, "other");
        assert_eq!(p.bulk_density_g_cm3, 0.4);
        assert_eq!(p.t_agg_max_pa, 100.0);
        assert!(serde_json::from_str::<CometParams>(r#"{"bulk_density": 0.4}"#).is_err());
        let back: CometParams = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
        assert_eq!(back, p);
    }

    #[test]
    fn bad_scalars_are_rejected_with_their_name() {
        for (mutate, name) in [
            (
                (|p: &mut CometParams| p.t_agg_min_pa = 0.0) as fn(&mut CometParams),
                "t_agg_min_pa",
            ),
            (|p| p.t_agg_max_pa = -3.0, "t_agg_max_pa"),
            (|p| p.t_agg_max_pa = 1.0, "t_agg_max_pa"),
            (|p| p.bulk_density_g_cm3 = f64::NAN, "bulk_density_g_cm3"),
            (|p| p.diameter_km = 0.0, "diameter_km"),
            (|p| p.ice_mass_fraction = 1.5, "ice_mass_fraction"),
            (|p| p.phi_p_cap = 0.75, "phi_p_cap"),
            (|p| p.contact_c = Some(0.0), "contact_c"),
        ] {
            let mut p = CometParams::default();
            mutate(&mut p);
            let e = p.validate().unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
    }
}
