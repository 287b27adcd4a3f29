//! Adapter from the jkr-contact engine to the run driver's [`Dynamics`] trait.
//!
//! Placeholder until `jkr_contact::engine` lands: building the dynamics fails with a clear error.

use crate::error::{CollisionError, Result};
use crate::run::Dynamics;
use crate::scene::Scene;
use glam::DVec3;

/// The jkr-contact engine running a collision scene (open boundaries).
#[derive(Debug)]
pub(crate) struct EngineDynamics {
    _private: (),
}

impl EngineDynamics {
    pub(crate) fn new(_scene: &Scene, _k_n: f64, _dt_s: f64) -> Result<Self> {
        Err(CollisionError::Engine(
            "jkr_contact::engine is not available in this build yet".into(),
        ))
    }
}

impl Dynamics for EngineDynamics {
    fn advance(&mut self, _n: u64) -> Result<()> {
        unreachable!()
    }
    fn positions_cm(&self) -> &[DVec3] {
        unreachable!()
    }
    fn velocities_cm_s(&self) -> &[DVec3] {
        unreachable!()
    }
    fn contact_pairs(&self, _out: &mut Vec<(u32, u32)>) {
        unreachable!()
    }
    fn energy_error(&self) -> f64 {
        unreachable!()
    }
    fn energy_ledger(&self) -> serde_json::Value {
        unreachable!()
    }
}
