//! # jkr-contact
//!
//! Monomer contact physics for dust aggregates: the JKR normal interaction with sliding,
//! rolling and twisting springs on contact pointers (Dominik & Tielens 1997; Wada et al. 2007),
//! the material constants they need, and a deterministic parallel particle engine with an
//! energy ledger. CGS units throughout.
//!
//! ```
//! use glam::DVec3;
//! use jkr_contact::engine::{Boundary, Engine, EngineConfig, State};
//! use jkr_contact::Material;
//!
//! let ice = Material::ice();
//! let c = ice.constants().unwrap();
//! // The undamped head-on sticking speed of two ice monomers is about 5.95 m/s.
//! assert!((c.v_stick_cm_s - 595.0).abs() < 2.0);
//!
//! // Two monomers touching at their equilibrium compression, at rest: a bonded pair.
//! let d = 2.0 * c.r0_cm - c.delta_0_cm;
//! let positions = vec![DVec3::ZERO, DVec3::new(d, 0.0, 0.0)];
//! let config = EngineConfig::with_default_dt(&c, 0.0, Boundary::Open);
//! let mut engine = Engine::new(&ice, State::at_rest(positions), config).unwrap();
//! let start = engine.ledger();
//! engine.run(1000);
//! assert_eq!(engine.contact_count(), 1);
//! assert!(engine.ledger().relative_error_since(&start) < 1e-12);
//! ```

pub mod checkpoint;
pub mod contact_graph;
pub mod engine;
pub mod io;
pub mod jkr;
mod ledger;
pub mod limits;
mod material;
pub mod pair;
pub mod stdout;
pub mod synthetic;
pub mod two_body;

/// The git revision this workspace was built from (`unknown` outside a git checkout), for the
/// provenance of every output file.
pub const GIT_REVISION: &str = env!("PEBBLE_CONTACT_GIT_REV");

pub use engine::{Boundary, ContactRecord, Engine, EngineConfig, EngineError, State, StateFile};
pub use ledger::EnergyLedger;
pub use material::{Material, MaterialConstants, MaterialError};
