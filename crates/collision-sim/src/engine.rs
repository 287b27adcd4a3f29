//! Adapter from the jkr-contact engine to the run driver's [`Dynamics`] trait: open
//! boundaries, no periodic images, `k_n` as given (0 in collisions costs nothing).

use glam::DVec3;
use jkr_contact::engine::{Boundary, Engine, EngineConfig, EngineSnapshot, State};
use jkr_contact::{EnergyLedger, Material};

use crate::dynamics::Dynamics;
use crate::error::{CollisionError, Result};

/// The jkr-contact engine running a collision scene.
#[derive(Debug)]
pub(crate) struct EngineDynamics {
    engine: Engine,
    ledger0: EnergyLedger,
}

impl EngineDynamics {
    /// The engine of a scene's `state` (taken by value, not copied) in open space.
    pub(crate) fn new(material: &Material, state: State, k_n: f64, dt_s: f64) -> Result<Self> {
        let config = EngineConfig {
            dt_s,
            k_n,
            boundary: Boundary::Open,
        };
        let engine = Engine::new(material, state, config)
            .map_err(|e| CollisionError::Engine(e.to_string()))?;
        let ledger0 = engine.ledger();
        Ok(Self { engine, ledger0 })
    }

    /// The engine of a checkpoint: its exact snapshot and the run's initial ledger.
    pub(crate) fn from_snapshot(snapshot: EngineSnapshot, ledger0: EnergyLedger) -> Result<Self> {
        let engine =
            Engine::from_snapshot(snapshot).map_err(|e| CollisionError::Engine(e.to_string()))?;
        Ok(Self { engine, ledger0 })
    }
}

impl Dynamics for EngineDynamics {
    fn advance(&mut self, n: u64) -> Result<()> {
        self.engine.run(n);
        Ok(())
    }
    fn positions_cm(&self) -> &[DVec3] {
        self.engine.positions()
    }
    fn velocities_cm_s(&self) -> &[DVec3] {
        self.engine.velocities()
    }
    fn contact_pairs(&self, out: &mut Vec<(u32, u32)>) {
        self.engine.contact_pairs(out);
    }
    fn energy_error(&self) -> f64 {
        self.engine.ledger().relative_error_since(&self.ledger0)
    }
    fn energy_ledger(&self) -> serde_json::Value {
        serde_json::json!({
            "initial": self.ledger0,
            "final": self.engine.ledger(),
        })
    }
    fn ledgers(&self) -> Option<(EnergyLedger, EnergyLedger)> {
        Some((self.ledger0, self.engine.ledger()))
    }
    fn snapshot(&self) -> Option<(EngineSnapshot, EnergyLedger)> {
        Some((self.engine.snapshot(), self.ledger0))
    }
}
