//! # contact-model
//!
//! The analytic model of the contact surface between two colliding pebbles (Tatsuuma et al.
//! 2025, Section 3 and Appendices A-D): the compressed filling factor phi_e(a/r_p) (Eq. 6),
//! the collision velocity v0(a/r_p) (Eq. 14) and its inverse, the number of contact points
//! (Eq. 15), model 2 (Appendix A), the low-velocity power law (Appendix D, corrected), fits of
//! C, C_con and C_2 to simulation data (Appendix C) and the Monte Carlo error of the 2-D
//! characteristic radius (Appendix B). CGS units; every quantity's unit is in its name.
//!
//! ```
//! use contact_model::{ContactModel, Material};
//! let model = ContactModel::new(&Material::ice(), 0.1)?;
//! let v0 = model.v0_cm_s(0.2)?; // paper Eq. 14 with C = 1.5
//! let sol = model.contact(v0)?; // and back
//! assert!((sol.a_over_rp - 0.2).abs() < 1e-12 && !sol.saturated);
//! // At small v0 the contact radius follows a/r_p ~ v0^(1/2).
//! let x = model.contact(1e-3)?.a_over_rp;
//! assert!((model.power_law_a_over_rp(1e-3)? / x - 1.0).abs() < 1e-3);
//! # Ok::<(), contact_model::ModelError>(())
//! ```

pub mod bootstrap;
pub mod data;
mod error;
pub mod fit;
mod model;
pub mod montecarlo;
pub mod plot;
mod saturation;
pub mod skip;

pub use data::{load_fit_points, synthetic_rows, DataRow, FitPoint, Selection, SyntheticSpec};
pub use error::ModelError;

/// Most points of one curve or table (`curve`, `fit --points`, comet67p `table`): far beyond
/// any plot's resolution, and it bounds the memory and time of a request (issue 21 §3).
pub const MAX_CURVE_POINTS: usize = 100_000;
pub use bootstrap::{bootstrap, BootstrapResult, Resample, MAX_BOOTSTRAP};
pub use fit::{fit_c, fit_c2, fit_c_con, FitOptions, FitResult, FitTarget, Sigma2Curve};
pub use jkr_contact::Material;
pub use model::{
    compressive_strength_dyn_cm2, volume_loss_over_rp3, ContactModel, ContactSolution, Model,
    Saturation, C2_DEFAULT, C_CON_DEFAULT, C_DEFAULT, PHI_MAX,
};
pub use montecarlo::{mc_error, mc_table, McStats, McTable};
pub use saturation::SaturationKind;
pub use skip::{SkipCounts, SkipReason};
