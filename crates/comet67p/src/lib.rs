//! # comet67p
//!
//! The paper's Section 5 (Tatsuuma et al. 2025): from a comet's tensile strength T_agg and bulk
//! density to the contact-to-pebble radius ratio a/r_p of its pebbles (Eqs. 18-19), the allowed
//! microscopic filling factor phi_p (Eq. 21), the collision velocity v0 that made the contacts
//! (the contact model of crate `contact-model`, Eqs. 6 and 14, with phi_s = phi_p), the
//! self-gravity pressure on a contact against the compressive strength (Eqs. 5 and 24), and the
//! bouncing-limited pebble radius (Oshiro et al. 2025, Eqs. 25-26).
//!
//! CGS internally; outputs carry their unit in every name (pressures in SI Pa, r_bounce in um).
//! All inputs are a [`CometParams`] whose defaults are the paper's 67P values.
//!
//! ```
//! use comet67p::{CometParams, Inversion, PebbleComposition};
//! let params = CometParams::default(); // 67P: T_agg 1.5-100 Pa, rho_bulk 0.532 g/cm^3
//! let ice = Inversion::new(&params, PebbleComposition::Ice).unwrap();
//! // Paper Eq. 21: phi_p > 0.50 for ice pebbles (rho_0,ice+sil = 1.45 g/cm^3).
//! assert!((ice.phi_range().phi_p_min - 0.50).abs() < 0.01);
//! let row = ice.evaluate(1.5, 0.6).unwrap();
//! assert!(row.a_over_rp > 0.002 && row.a_over_rp < 0.02);
//! ```

mod bounce;
mod contact;
mod error;
mod figure;
mod gravity;
mod inversion;
mod packing;
mod params;
mod pebble;
mod roots;
mod summary;
mod tensile;
mod units;

pub use bounce::{bounce_mass_g, bounce_radius_cm};
pub use error::CometError;
pub use figure::{render_svg, write_figure};
pub use gravity::{
    central_pressure_dyn_cm2, comet_mass_g, diameter_for_central_pressure_km,
    pebble_contact_pressure_dyn_cm2, G_CGS,
};
pub use inversion::{Inversion, InversionRow};
pub use packing::PhiRange;
pub use params::{BounceDensity, CometParams, IceM0};
pub use pebble::{mixed_density_g_cm3, Pebble, PebbleComposition};
pub use summary::{
    summarise, summarise_composition, CometSummary, CompositionSummary, TAggSummary,
};
pub use tensile::{contact_ratio, pebble_tensile_strength_dyn_cm2};
pub use units::{dyn_cm2_to_pa, pa_to_dyn_cm2, CM_PER_KM, PA_PER_DYN_CM2, UM_PER_CM};
