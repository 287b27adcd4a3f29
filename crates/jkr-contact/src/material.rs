//! Monomer materials and every constant derived from them, in one place.
//!
//! All quantities are CGS. The presets are the paper's Table 1 (Tatsuuma et al. 2025);
//! the derived constants follow `docs/physics.md` §1 (Dominik & Tielens 1997,
//! Wada et al. 2007) for identical monomers.

use std::f64::consts::PI;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::jkr;

/// Errors raised while building or loading a [`Material`].
#[derive(Debug, thiserror::Error)]
pub enum MaterialError {
    /// A preset name that is neither `ice` nor `silicate` and not a readable file.
    #[error("unknown material '{0}': use 'ice', 'silicate' or the path of a material JSON file")]
    Unknown(String),
    /// A parameter outside its physical range.
    #[error("material parameter {name} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Parameter name with its unit, as in the JSON file.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// Human-readable allowed range.
        allowed: &'static str,
    },
    /// The material file could not be read.
    #[error("cannot read material file {path}: {source}")]
    Io {
        /// The file path.
        path: String,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// The material file is not valid material JSON.
    #[error("malformed material file {path}: {source}")]
    Json {
        /// The file path.
        path: String,
        /// The underlying parse error.
        source: serde_json::Error,
    },
}

/// The six material parameters of a monomer (paper Table 1), CGS units.
///
/// This is also the user-defined material JSON format, e.g.
/// `{"name": "ice", "r0_cm": 1e-5, "density_g_cm3": 1.0, "surface_energy_erg_cm2": 100.0,
///   "poisson_ratio": 0.25, "young_modulus_dyn_cm2": 7e10, "xi_crit_cm": 8e-8}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Name used in outputs.
    pub name: String,
    /// Monomer radius r0 (cm).
    pub r0_cm: f64,
    /// Material density rho0 (g cm^-3).
    pub density_g_cm3: f64,
    /// Surface energy gamma of one surface (erg cm^-2 = mJ m^-2).
    pub surface_energy_erg_cm2: f64,
    /// Poisson's ratio nu, in (-1, 0.5).
    pub poisson_ratio: f64,
    /// Young's modulus E (dyn cm^-2; 1 GPa = 1e10 dyn cm^-2).
    pub young_modulus_dyn_cm2: f64,
    /// Critical rolling displacement xi_crit (cm; 1 Angstrom = 1e-8 cm).
    pub xi_crit_cm: f64,
}

impl Material {
    /// Ice, paper Table 1: r0 = 0.1 um, rho = 1.0 g/cm^3, gamma = 100 mJ/m^2, nu = 0.25,
    /// E = 7 GPa, xi_crit = 8 Angstrom.
    pub fn ice() -> Self {
        Self {
            name: "ice".into(),
            r0_cm: 1e-5,
            density_g_cm3: 1.0,
            surface_energy_erg_cm2: 100.0,
            poisson_ratio: 0.25,
            young_modulus_dyn_cm2: 7e10,
            xi_crit_cm: 8e-8,
        }
    }

    /// Silicate, paper Table 1: r0 = 0.1 um, rho = 2.65 g/cm^3, gamma = 20 mJ/m^2,
    /// nu = 0.17, E = 54 GPa, xi_crit = 20 Angstrom.
    pub fn silicate() -> Self {
        Self {
            name: "silicate".into(),
            r0_cm: 1e-5,
            density_g_cm3: 2.65,
            surface_energy_erg_cm2: 20.0,
            poisson_ratio: 0.17,
            young_modulus_dyn_cm2: 54e10,
            xi_crit_cm: 20e-8,
        }
    }

    /// A preset by name (`ice`, `silicate`), otherwise a material JSON file path.
    pub fn from_name_or_file(spec: &str) -> Result<Self, MaterialError> {
        match spec {
            "ice" => Ok(Self::ice()),
            "silicate" => Ok(Self::silicate()),
            // Anything spelled like a path is read as one, so that a missing file is
            // "no such file" naming it, not "unknown material".
            path if Path::new(path).exists() || looks_like_path(path) => {
                Self::from_json_file(Path::new(path))
            }
            other => Err(MaterialError::Unknown(other.to_string())),
        }
    }

    /// Loads and validates a user-defined material from a JSON file.
    pub fn from_json_file(path: &Path) -> Result<Self, MaterialError> {
        let text = std::fs::read_to_string(path).map_err(|source| MaterialError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let m: Material = serde_json::from_str(&text).map_err(|source| MaterialError::Json {
            path: path.display().to_string(),
            source,
        })?;
        m.validate()?;
        Ok(m)
    }

    /// Checks that every parameter is finite and in its physical range.
    pub fn validate(&self) -> Result<(), MaterialError> {
        let positive: [(&'static str, f64); 5] = [
            ("r0_cm", self.r0_cm),
            ("density_g_cm3", self.density_g_cm3),
            ("surface_energy_erg_cm2", self.surface_energy_erg_cm2),
            ("young_modulus_dyn_cm2", self.young_modulus_dyn_cm2),
            ("xi_crit_cm", self.xi_crit_cm),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(MaterialError::OutOfRange {
                    name,
                    value,
                    allowed: "finite and > 0",
                });
            }
        }
        let nu = self.poisson_ratio;
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return Err(MaterialError::OutOfRange {
                name: "poisson_ratio",
                value: nu,
                allowed: "(-1, 0.5)",
            });
        }
        Ok(())
    }

    /// Every derived constant of this material (validates first).
    pub fn constants(&self) -> Result<MaterialConstants, MaterialError> {
        self.validate()?;
        let c = MaterialConstants::derive(self);
        c.check_finite()?;
        Ok(c)
    }

    /// Monomer mass m0 = (4/3) pi r0^3 rho0 (g).
    pub fn monomer_mass_g(&self) -> f64 {
        4.0 / 3.0 * PI * self.r0_cm.powi(3) * self.density_g_cm3
    }

    /// Rolling energy E_roll = 6 pi^2 gamma r0 xi_crit (erg), paper Eq. 1; see docs/physics.md
    /// Ambiguity A1 for why r0 (not the reduced radius) is right with the W07 constants.
    pub fn rolling_energy_erg(&self) -> f64 {
        6.0 * PI * PI * self.surface_energy_erg_cm2 * self.r0_cm * self.xi_crit_cm
    }
}

/// Every constant derived from a [`Material`] for identical monomers (CGS, unit in each name).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MaterialConstants {
    /// Material name.
    pub material: String,
    /// Monomer radius r0.
    pub r0_cm: f64,
    /// Reduced radius R = r0/2.
    pub r_reduced_cm: f64,
    /// Effective Young's modulus E* = E / (2 (1 - nu^2)).
    pub e_star_dyn_cm2: f64,
    /// Shear modulus G = E / (2 (1 + nu)).
    pub g_shear_dyn_cm2: f64,
    /// Mindlin tangential modulus G* = G / (2 (2 - nu)), used by the sliding spring.
    pub g_star_dyn_cm2: f64,
    /// Twisting modulus [1/G + 1/G]^-1 = G/2 (docs/physics.md Ambiguity A4).
    pub g_twist_dyn_cm2: f64,
    /// Equilibrium contact radius a0 = (9 pi gamma R^2 / E*)^(1/3).
    pub a0_cm: f64,
    /// Pull-off force F_c = 3 pi gamma R.
    pub f_c_dyn: f64,
    /// Critical (break) separation delta_c = a0^2 / (2 6^(1/3) R).
    pub delta_c_cm: f64,
    /// Equilibrium compression delta_0 = a0^2 / (3 R).
    pub delta_0_cm: f64,
    /// Normal stiffness at equilibrium dF/d delta = (6/5) E* a0.
    pub k_normal_dyn_cm: f64,
    /// Sliding spring k_s = 8 a0 G* (W07).
    pub k_s_dyn_cm: f64,
    /// Rolling spring k_r = 4 F_c / R (W07).
    pub k_r_dyn_cm: f64,
    /// Twisting spring k_t = (16/3) G_tw a0^3.
    pub k_t_erg: f64,
    /// Critical rolling displacement xi_crit (material parameter).
    pub xi_crit_cm: f64,
    /// Critical sliding displacement xi_s,crit = (2 - nu) a0 / (16 pi).
    pub xi_s_crit_cm: f64,
    /// Critical twisting angle phi_crit = 1 / (16 pi).
    pub phi_t_crit_rad: f64,
    /// Rolling energy E_roll = 6 pi^2 gamma r0 xi_crit (paper Eq. 1).
    pub e_roll_erg: f64,
    /// Breaking energy |U_n(x=1) - U_n(x=6^(-2/3))| (= 1.5426 F_c delta_c).
    pub e_break_erg: f64,
    /// Energy lost in one make (delta = 0) / break (delta = -delta_c) cycle (= 0.9355 F_c delta_c).
    pub e_cycle_erg: f64,
    /// Head-on sticking threshold of two free monomers in the undamped model:
    /// (1/2)(m0/2) v^2 = e_cycle.
    pub v_stick_cm_s: f64,
    /// Characteristic time t_c = 0.95 r0^(7/6) rho^(1/2) gamma^(-1/6) E*^(-1/3) (W07).
    pub t_c_s: f64,
    /// Monomer mass m0 = (4/3) pi r0^3 rho0.
    pub m0_g: f64,
    /// Moment of inertia I0 = (2/5) m0 r0^2.
    pub i0_g_cm2: f64,
    /// Critical rolling torque 4 F_c xi_crit (sets the rolling friction).
    pub rolling_torque_crit_dyn_cm: f64,
}

impl MaterialConstants {
    /// Every derived constant finite and > 0: finite but extreme inputs (r0 = 1e300 cm) can
    /// overflow to inf or underflow to 0, which would reach the JSON outputs as `null`.
    fn check_finite(&self) -> Result<(), MaterialError> {
        let all = [
            ("r_reduced_cm", self.r_reduced_cm),
            ("e_star_dyn_cm2", self.e_star_dyn_cm2),
            ("g_shear_dyn_cm2", self.g_shear_dyn_cm2),
            ("g_star_dyn_cm2", self.g_star_dyn_cm2),
            ("a0_cm", self.a0_cm),
            ("f_c_dyn", self.f_c_dyn),
            ("delta_c_cm", self.delta_c_cm),
            ("delta_0_cm", self.delta_0_cm),
            ("k_normal_dyn_cm", self.k_normal_dyn_cm),
            ("k_s_dyn_cm", self.k_s_dyn_cm),
            ("k_r_dyn_cm", self.k_r_dyn_cm),
            ("k_t_erg", self.k_t_erg),
            ("xi_s_crit_cm", self.xi_s_crit_cm),
            ("e_roll_erg", self.e_roll_erg),
            ("e_break_erg", self.e_break_erg),
            ("e_cycle_erg", self.e_cycle_erg),
            ("v_stick_cm_s", self.v_stick_cm_s),
            ("t_c_s", self.t_c_s),
            ("m0_g", self.m0_g),
            ("i0_g_cm2", self.i0_g_cm2),
            (
                "rolling_torque_crit_dyn_cm",
                self.rolling_torque_crit_dyn_cm,
            ),
        ];
        for (name, value) in all {
            if !(value.is_finite() && value > 0.0) {
                return Err(MaterialError::OutOfRange {
                    name,
                    value,
                    allowed: "a finite value > 0 (derived constant; the material's inputs are \
                              too extreme for f64)",
                });
            }
        }
        Ok(())
    }

    fn derive(m: &Material) -> Self {
        let r0 = m.r0_cm;
        let nu = m.poisson_ratio;
        let gamma = m.surface_energy_erg_cm2;
        let r_red = r0 / 2.0;
        let e_star = m.young_modulus_dyn_cm2 / (2.0 * (1.0 - nu * nu));
        let g = m.young_modulus_dyn_cm2 / (2.0 * (1.0 + nu));
        let g_star = g / (2.0 * (2.0 - nu));
        let g_tw = g / 2.0;
        let a0 = (9.0 * PI * gamma * r_red * r_red / e_star).cbrt();
        let f_c = 3.0 * PI * gamma * r_red;
        let delta_c = a0 * a0 / (2.0 * 6f64.cbrt() * r_red);
        let delta_0 = a0 * a0 / (3.0 * r_red);
        let m0 = m.monomer_mass_g();
        // U_n in units of F_c delta_c (docs/physics.md §1.2). With U_n a primitive of the repulsive
        // force, the potential *rises* from equilibrium to the break point, so the work to
        // separate is U_n(6^(-2/3)) - U_n(1); docs/physics.md writes the same magnitude with the
        // opposite sign convention (U = -primitive).
        let e_break =
            (jkr::potential_norm(jkr::X_BREAK) - jkr::potential_norm(1.0)) * f_c * delta_c;
        let e_cycle =
            (jkr::potential_norm(jkr::X_BREAK) - jkr::potential_norm(jkr::X_MAKE)) * f_c * delta_c;
        Self {
            material: m.name.clone(),
            r0_cm: r0,
            r_reduced_cm: r_red,
            e_star_dyn_cm2: e_star,
            g_shear_dyn_cm2: g,
            g_star_dyn_cm2: g_star,
            g_twist_dyn_cm2: g_tw,
            a0_cm: a0,
            f_c_dyn: f_c,
            delta_c_cm: delta_c,
            delta_0_cm: delta_0,
            k_normal_dyn_cm: 1.2 * e_star * a0,
            k_s_dyn_cm: 8.0 * a0 * g_star,
            k_r_dyn_cm: 4.0 * f_c / r_red,
            k_t_erg: 16.0 / 3.0 * g_tw * a0.powi(3),
            xi_crit_cm: m.xi_crit_cm,
            xi_s_crit_cm: (2.0 - nu) * a0 / (16.0 * PI),
            phi_t_crit_rad: 1.0 / (16.0 * PI),
            e_roll_erg: m.rolling_energy_erg(),
            e_break_erg: e_break,
            e_cycle_erg: e_cycle,
            v_stick_cm_s: (4.0 * e_cycle / m0).sqrt(),
            t_c_s: 0.95
                * r0.powf(7.0 / 6.0)
                * m.density_g_cm3.sqrt()
                * gamma.powf(-1.0 / 6.0)
                * e_star.powf(-1.0 / 3.0),
            m0_g: m0,
            i0_g_cm2: 0.4 * m0 * r0 * r0,
            rolling_torque_crit_dyn_cm: 4.0 * f_c * m.xi_crit_cm,
        }
    }
}

/// A material spec that names a file rather than a preset: a folder separator or `.json`.
fn looks_like_path(spec: &str) -> bool {
    spec.contains(std::path::MAIN_SEPARATOR) || spec.contains('/') || spec.ends_with(".json")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// Expected values: docs/physics.md §6.1 table (hand-derived from the closed forms, 4-5
    /// digits).
    #[test]
    fn ice_constants_match_reference_table() {
        let c = Material::ice().constants().unwrap();
        assert!(rel(c.e_star_dyn_cm2, 3.733e10) < 1e-3);
        assert!(rel(c.a0_cm, 1.2371e-6) < 1e-4);
        assert!(rel(c.f_c_dyn, 4.7124e-3) < 1e-4);
        assert!(rel(c.delta_c_cm, 8.4225e-8) < 1e-4);
        assert!(rel(c.delta_0_cm, 1.0203e-7) < 1e-4);
        assert!(rel(c.e_break_erg, 6.122e-10) < 1e-3);
        assert!(rel(c.e_roll_erg, 4.737e-9) < 1e-3);
        assert!(rel(c.k_r_dyn_cm, 3.770e3) < 1e-3);
        assert!(rel(c.k_s_dyn_cm, 7.918e4) < 1e-3);
        assert!(rel(c.k_t_erg, 1.414e-7) < 1e-3);
        assert!(rel(c.xi_s_crit_cm, 4.31e-8) < 2e-3);
        assert!(rel(c.t_c_s, 1.937e-10) < 1e-3);
        assert!(rel(c.m0_g, 4.189e-15) < 1e-3);
        // E_break = 1.5426 F_c delta_c and the cycle loss 0.9355 F_c delta_c (docs/physics.md
        // §1.2).
        assert!(rel(c.e_break_erg / (c.f_c_dyn * c.delta_c_cm), 1.5426) < 1e-4);
        assert!(rel(c.e_cycle_erg / (c.f_c_dyn * c.delta_c_cm), 0.9355) < 1e-4);
        // Undamped head-on sticking threshold, docs/physics.md §6.1: 5.95 m/s.
        assert!(rel(c.v_stick_cm_s, 595.0) < 2e-3);
    }

    #[test]
    fn silicate_constants_match_reference_table() {
        let c = Material::silicate().constants().unwrap();
        assert!(rel(c.e_star_dyn_cm2, 2.780e11) < 1e-3);
        assert!(rel(c.a0_cm, 3.7047e-7) < 1e-4);
        assert!(rel(c.f_c_dyn, 9.4248e-4) < 1e-4);
        assert!(rel(c.delta_c_cm, 7.5531e-9) < 1e-4);
        assert!(rel(c.e_roll_erg, 2.369e-9) < 1e-3);
        assert!(rel(c.k_s_dyn_cm, 1.869e5) < 1e-3);
        assert!(rel(c.k_t_erg, 3.129e-8) < 1e-3);
        assert!(rel(c.t_c_s, 2.111e-10) < 1e-3);
        assert!(rel(c.v_stick_cm_s, 49.0) < 1e-2);
    }

    /// delta_0 = 6^(1/3)(2/3) delta_c = 1.2114 delta_c, both from a0^2/R (docs/physics.md §1.1).
    #[test]
    fn delta0_over_deltac_is_closed_form() {
        let c = Material::ice().constants().unwrap();
        assert!(rel(c.delta_0_cm / c.delta_c_cm, 2.0 * 6f64.cbrt() / 3.0) < 1e-14);
    }

    #[test]
    fn bad_parameters_are_rejected_with_their_name() {
        let mut m = Material::ice();
        m.poisson_ratio = 0.5;
        let e = m.constants().unwrap_err().to_string();
        assert!(
            e.contains("poisson_ratio") && e.contains("(-1, 0.5)"),
            "{e}"
        );
        let mut m = Material::ice();
        m.r0_cm = f64::NAN;
        assert!(m.constants().unwrap_err().to_string().contains("r0_cm"));
        assert!(matches!(
            Material::from_name_or_file("unobtainium"),
            Err(MaterialError::Unknown(_))
        ));
        for spec in ["no-such-dir/m.json", "missing.json"] {
            let e = Material::from_name_or_file(spec).unwrap_err();
            assert!(matches!(e, MaterialError::Io { .. }), "{e}");
            let msg = e.to_string();
            assert!(msg.contains(spec) && msg.contains("No such file"), "{msg}");
        }
    }

    #[test]
    fn json_round_trip_of_a_user_material() {
        let m = Material::silicate();
        let text = serde_json::to_string(&m).unwrap();
        let back: Material = serde_json::from_str(&text).unwrap();
        assert_eq!(m, back);
    }
}
