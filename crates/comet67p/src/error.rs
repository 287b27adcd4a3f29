//! The one error type of the crate: every user-input problem becomes a [`CometError`].

use jkr_contact::MaterialError;

/// Everything that can go wrong in the 67P inversion. Messages name the offending quantity with
/// its unit and the allowed range, so the CLI can print them as they are.
#[derive(Debug, thiserror::Error)]
pub enum CometError {
    /// A comet or model parameter outside its physical range (e.g. `t_agg_min_pa <= 0`).
    #[error("parameter {name} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Parameter name with its unit, as in the params JSON / CLI flag.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// Human-readable allowed range.
        allowed: String,
    },
    /// The bulk density cannot be reached by closest-packed pebbles of this composition:
    /// paper Eq. 21 (`eq:phi_pebble`) needs rho_bulk / (rho_0 phi_max) < phi_max.
    #[error(
        "bulk density {rho_bulk_g_cm3} g/cm^3 is too high for {composition} pebbles: closest-packed \
         pebbles (phi_agg = phi_max) of closest-packed monomers (phi_p = phi_max) reach only \
         rho_0 phi_max^2 = {limit_g_cm3:.4} g/cm^3 (rho_0 = {rho0_g_cm3:.4} g/cm^3), so no phi_p \
         satisfies Eq. 21"
    )]
    BulkDensityTooHigh {
        /// Pebble composition name.
        composition: String,
        /// The requested bulk density (g cm^-3).
        rho_bulk_g_cm3: f64,
        /// Material density of the pebble's monomers (g cm^-3).
        rho0_g_cm3: f64,
        /// rho_0 phi_max^2 (g cm^-3).
        limit_g_cm3: f64,
    },
    /// The allowed phi_p interval lies entirely above the cap where v0 is evaluated.
    #[error(
        "no phi_p to evaluate for {composition} pebbles: the lower bound {phi_p_min:.4} (Eq. 21) \
         is not below the v0 cap phi_p_cap = {phi_p_cap}"
    )]
    EmptyRange {
        /// Pebble composition name.
        composition: String,
        /// Lower bound of Eq. 21.
        phi_p_min: f64,
        /// The cap phi_p <= phi_p_cap (paper: 0.7).
        phi_p_cap: f64,
    },
    /// A requested microscopic filling factor outside the evaluated range.
    #[error(
        "phi_p = {phi_p} is outside the allowed range [{min:.4}, {max:.4}] for {composition} \
         pebbles (lower bound: paper Eq. 21; upper bound: the v0 cap)"
    )]
    PhiOutOfRange {
        /// Pebble composition name.
        composition: String,
        /// The requested value.
        phi_p: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// The tensile-strength ratio gives a contact wider than the pebble (a/r_p >= 1).
    #[error(
        "T_agg = {t_agg_pa} Pa is not below the pebble's own tensile strength T_p = {t_p_pa:.4e} Pa \
         at phi_p = {phi_p}: a/r_p = sqrt(T_agg/T_p) would be >= 1"
    )]
    ContactWiderThanPebble {
        /// Comet tensile strength (Pa).
        t_agg_pa: f64,
        /// Pebble tensile strength (Pa).
        t_p_pa: f64,
        /// Filling factor.
        phi_p: f64,
    },
    /// A pebble composition that is neither `ice` nor `silicate`.
    #[error("unknown pebble material '{0}': use 'ice' or 'silicate'")]
    UnknownComposition(String),
    /// A monomer material could not be built or loaded.
    #[error(transparent)]
    Material(#[from] MaterialError),
    /// The contact model (crate `contact-model`) refused the input.
    #[error("contact model: {0}")]
    ContactModel(String),
    /// The params file could not be read.
    #[error("cannot read params file {path}: {source}")]
    ParamsIo {
        /// The file path.
        path: String,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// The params file is not valid params JSON.
    #[error("malformed params file {path}: {source}")]
    ParamsJson {
        /// The file path.
        path: String,
        /// The underlying parse error.
        source: serde_json::Error,
    },
    /// The figure could not be drawn or written.
    #[error("figure: {0}")]
    Figure(String),
}

/// A failed atomic write is a figure error naming the file.
impl From<jkr_contact::io::WriteError> for CometError {
    fn from(e: jkr_contact::io::WriteError) -> Self {
        let jkr_contact::io::WriteError::Io { path, source } = e;
        Self::Figure(format!("{}: {source}", path.display()))
    }
}
