//! Pebble compositions and the monomer materials they stand for (paper Section 5.1).

use std::fmt;
use std::str::FromStr;

use jkr_contact::Material;
use serde::{Deserialize, Serialize};

use crate::error::CometError;
use crate::params::{BounceDensity, CometParams, IceM0};

/// The two end-member compositions of the paper: 67P made only of ice pebbles or only of
/// silicate pebbles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum PebbleComposition {
    /// Monomers with a silicate core and an ice mantle (equal masses by default); surface
    /// properties (gamma, xi_crit, hence E_roll) are the ice mantle's.
    Ice,
    /// Bare silicate monomers.
    Silicate,
}

impl PebbleComposition {
    /// Both compositions, in the paper's plotting order (blue, orange).
    pub const ALL: [PebbleComposition; 2] = [PebbleComposition::Ice, PebbleComposition::Silicate];

    /// Lower-case name used in outputs and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            PebbleComposition::Ice => "ice",
            PebbleComposition::Silicate => "silicate",
        }
    }
}

impl fmt::Display for PebbleComposition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for PebbleComposition {
    type Err = CometError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "ice" => Ok(PebbleComposition::Ice),
            "silicate" => Ok(PebbleComposition::Silicate),
            other => Err(CometError::UnknownComposition(other.to_string())),
        }
    }
}

/// Density of a two-component monomer whose volumes add: 1/rho = f/rho_a + (1-f)/rho_b, with f
/// the mass fraction of component a (Tatsuuma et al. 2024 Eq. 5, docs/physics.md 5.3).
pub fn mixed_density_g_cm3(mass_fraction_a: f64, rho_a_g_cm3: f64, rho_b_g_cm3: f64) -> f64 {
    1.0 / (mass_fraction_a / rho_a_g_cm3 + (1.0 - mass_fraction_a) / rho_b_g_cm3)
}

/// One pebble composition resolved into numbers: the monomer material the contact model sees
/// and the material density rho_0 the geometry (Eqs. 21 and 26) uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Pebble {
    /// The composition.
    pub composition: PebbleComposition,
    /// Monomer material given to the contact model: gamma, r0 and xi_crit (hence E_roll) and the
    /// density in m0. For ice pebbles this is the ice preset with the density chosen by
    /// [`IceM0`] (a user-defined [`Material`] named `ice+silicate` when the mix is used).
    pub monomer: Material,
    /// Material density rho_0 of the monomers (g cm^-3) for the phi_p bound (Eq. 21); for ice
    /// pebbles rho_0,ice+sil.
    pub rho0_g_cm3: f64,
    /// Density converting m_bounce to r_bounce (g cm^-3), paper Eq. 26.
    pub bounce_rho0_g_cm3: f64,
}

impl Pebble {
    /// Resolves `composition` from the materials and choices in `params`.
    pub fn new(composition: PebbleComposition, params: &CometParams) -> Result<Self, CometError> {
        let mut ice = Material::from_name_or_file(&params.ice_material)?;
        let mut silicate = Material::from_name_or_file(&params.silicate_material)?;
        if let Some(r0) = params.r0_cm {
            ice.r0_cm = r0;
            silicate.r0_cm = r0;
        }
        // constants(), not validate(): inputs whose derived values overflow are refused too.
        ice.constants()?;
        silicate.constants()?;
        // paper Section 5.1: equal-mass silicate core and ice mantle, rho_0,ice+sil = 1.45.
        let rho_mix = mixed_density_g_cm3(
            params.ice_mass_fraction,
            ice.density_g_cm3,
            silicate.density_g_cm3,
        );
        let (monomer, rho0) = match composition {
            PebbleComposition::Ice => {
                let monomer = match params.ice_m0 {
                    IceM0::Mix => Material {
                        name: format!("{}+{}", ice.name, silicate.name),
                        density_g_cm3: rho_mix,
                        ..ice
                    },
                    IceM0::Pure => ice,
                };
                (monomer, rho_mix)
            }
            PebbleComposition::Silicate => {
                let rho = silicate.density_g_cm3;
                (silicate, rho)
            }
        };
        let bounce_rho0 = match params.bounce_density {
            BounceDensity::Own => rho0,
            BounceDensity::IceSilMix => rho_mix,
        };
        Ok(Self {
            composition,
            monomer,
            rho0_g_cm3: rho0,
            bounce_rho0_g_cm3: bounce_rho0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ice_silicate_mix_density_is_derived_from_the_presets() {
        // 1 / (0.5/1.0 + 0.5/2.65) = 1 / (0.5 + 0.188679) = 1 / 0.688679 = 1.45205
        // (docs/physics.md 5.3).
        let p = Pebble::new(PebbleComposition::Ice, &CometParams::default()).unwrap();
        assert!((p.rho0_g_cm3 - 1.45205).abs() < 1e-5, "{}", p.rho0_g_cm3);
        assert_eq!(p.monomer.density_g_cm3, p.rho0_g_cm3);
        // Surface properties (E_roll) stay the ice preset's.
        assert_eq!(
            p.monomer.rolling_energy_erg(),
            Material::ice().rolling_energy_erg()
        );
        assert_eq!(p.bounce_rho0_g_cm3, p.rho0_g_cm3);
    }

    #[test]
    fn pure_ice_m0_keeps_the_preset_density_but_not_in_the_geometry() {
        let params = CometParams {
            ice_m0: IceM0::Pure,
            ..CometParams::default()
        };
        let p = Pebble::new(PebbleComposition::Ice, &params).unwrap();
        assert_eq!(p.monomer, Material::ice());
        assert!((p.rho0_g_cm3 - 1.45205).abs() < 1e-5);
    }

    #[test]
    fn silicate_pebbles_use_the_silicate_preset() {
        let p = Pebble::new(PebbleComposition::Silicate, &CometParams::default()).unwrap();
        assert_eq!(p.monomer, Material::silicate());
        assert_eq!(p.rho0_g_cm3, Material::silicate().density_g_cm3);
        let literal = CometParams {
            bounce_density: BounceDensity::IceSilMix,
            ..CometParams::default()
        };
        let p = Pebble::new(PebbleComposition::Silicate, &literal).unwrap();
        assert!((p.bounce_rho0_g_cm3 - 1.45205).abs() < 1e-5);
    }

    #[test]
    fn unknown_names_are_errors() {
        assert!(matches!(
            "water".parse::<PebbleComposition>(),
            Err(CometError::UnknownComposition(_))
        ));
        let params = CometParams {
            ice_material: "no-such-material".into(),
            ..CometParams::default()
        };
        assert!(matches!(
            Pebble::new(PebbleComposition::Ice, &params),
            Err(CometError::Material(_))
        ));
    }
}
