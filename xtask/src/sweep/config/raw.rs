//! The TOML file as written: serde's view of every table and key, with spans kept on the keys
//! that are range-checked later, so that a bad value is reported with its line.

use serde::Deserialize;
use toml::Spanned;

/// The file as written (spans kept for error messages). See `docs/sweep.md` for every key.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawConfig {
    pub(super) name: Spanned<String>,
    #[serde(default)]
    pub(super) description: String,
    pub(super) master_seed: u64,
    pub(super) pebbles: RawPebbles,
    pub(super) collision: RawCollision,
    #[serde(rename = "materials")]
    pub(super) materials: Spanned<Vec<RawMaterialGrid>>,
    #[serde(default)]
    pub(super) fit: RawFit,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPebbles {
    pub(super) cell_monomers: Spanned<i64>,
    pub(super) eight_cell: bool,
    pub(super) compression_strain_rate: Spanned<f64>,
    #[serde(default = "default_true")]
    pub(super) chain_compression: bool,
    #[serde(default)]
    pub(super) dt_over_tc: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) relax_max_steps: Option<Spanned<i64>>,
    #[serde(default)]
    pub(super) relax_kinetic_tolerance: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) compression_box_motion: Option<Spanned<String>>,
    #[serde(default)]
    pub(super) realizations: Option<Spanned<i64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCollision {
    pub(super) dt_over_tc: Spanned<f64>,
    #[serde(default = "zero_spanned")]
    pub(super) k_n: Spanned<f64>,
    pub(super) orientations: Spanned<i64>,
    pub(super) max_steps: Spanned<i64>,
    #[serde(default)]
    pub(super) gap_over_r0: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) check_every_tc: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) settle_window_tc: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) settle_v_rel_frac: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) contact_change_tol: Option<Spanned<i64>>,
    #[serde(default)]
    pub(super) separation_window_tc: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMaterialGrid {
    pub(super) material: Spanned<String>,
    pub(super) phi_s: Spanned<Vec<f64>>,
    pub(super) v0_cm_s: Spanned<Vec<f64>>,
    #[serde(default)]
    pub(super) compression_strain_rate: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFit {
    #[serde(default = "default_fit_materials")]
    pub(super) materials: Spanned<Vec<String>>,
    #[serde(default = "zero_spanned")]
    pub(super) fiducial_v0_min_cm_s: Spanned<f64>,
    #[serde(default = "default_c_range")]
    pub(super) c_range: Spanned<Vec<f64>>,
    #[serde(default = "default_c_con_range")]
    pub(super) c_con_range: Spanned<Vec<f64>>,
    #[serde(default = "default_c2_range")]
    pub(super) c2_range: Spanned<Vec<f64>>,
}

impl Default for RawFit {
    fn default() -> Self {
        Self {
            materials: default_fit_materials(),
            fiducial_v0_min_cm_s: Spanned::new(0..0, 0.0),
            c_range: default_c_range(),
            c_con_range: default_c_con_range(),
            c2_range: default_c2_range(),
        }
    }
}

fn zero_spanned() -> Spanned<f64> {
    Spanned::new(0..0, 0.0)
}
fn default_true() -> bool {
    true
}
fn default_fit_materials() -> Spanned<Vec<String>> {
    Spanned::new(0..0, vec!["ice".into()])
}
fn default_c_range() -> Spanned<Vec<f64>> {
    Spanned::new(0..0, vec![0.05, 50.0])
}
fn default_c_con_range() -> Spanned<Vec<f64>> {
    Spanned::new(0..0, vec![0.01, 10.0])
}
fn default_c2_range() -> Spanned<Vec<f64>> {
    Spanned::new(0..0, vec![0.1, 500.0])
}
