//! The particle dynamics a collision run drives (`run.rs`). The real implementation wraps the
//! jkr-contact engine (`engine.rs`); tests can substitute simpler dynamics.

use glam::DVec3;

use crate::error::Result;
use jkr_contact::engine::EngineSnapshot;
use jkr_contact::EnergyLedger;

/// What the run driver needs from the particle dynamics (`docs/collisions.md`).
pub(crate) trait Dynamics {
    /// Advances `n` steps.
    fn advance(&mut self, n: u64) -> Result<()>;
    /// Monomer positions (cm).
    fn positions_cm(&self) -> &[DVec3];
    /// Monomer velocities (cm/s).
    fn velocities_cm_s(&self) -> &[DVec3];
    /// Current contact pairs (i, j), written into `out` (cleared first).
    fn contact_pairs(&self, out: &mut Vec<(u32, u32)>);
    /// Energy-ledger balance error, relative to the initial kinetic energy.
    fn energy_error(&self) -> f64;
    /// The energy ledger as key/value pairs (erg) for the summary.
    fn energy_ledger(&self) -> serde_json::Value;
    /// The ledgers at the start and now, for the energy budget (`budget.rs`); `None` for
    /// dynamics without one.
    fn ledgers(&self) -> Option<(jkr_contact::EnergyLedger, jkr_contact::EnergyLedger)> {
        None
    }
    /// The exact state and the initial ledger for a checkpoint; `None` for dynamics that
    /// cannot be checkpointed (test doubles).
    fn snapshot(&self) -> Option<(EngineSnapshot, EnergyLedger)> {
        None
    }
}
