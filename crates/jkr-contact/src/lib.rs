//! # jkr-contact
//!
//! Monomer contact physics for dust aggregates: the JKR normal interaction with sliding,
//! rolling and twisting springs on contact pointers (Dominik & Tielens 1997; Wada et al. 2007),
//! and the material constants they need. CGS units throughout.
//!
//! ```
//! use jkr_contact::Material;
//! let ice = Material::ice().constants().unwrap();
//! // The undamped head-on sticking speed of two ice monomers is about 5.95 m/s.
//! assert!((ice.v_stick_cm_s - 595.0).abs() < 2.0);
//! ```

pub mod jkr;
mod material;

pub use material::{Material, MaterialConstants, MaterialError};
