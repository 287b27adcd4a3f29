//! The energy ledger: kinetic, stored and dissipated energy per channel (docs/physics.md §1.6).
//!
//! Conservation law: `kinetic + stored + dissipated - boundary_work` is constant, where
//! `boundary_work_erg` is the work done on the system by the moving periodic images of a
//! shrinking or growing box (zero in an open system or a fixed box).

use serde::{Deserialize, Serialize};

/// Energy ledger of an engine at one instant (erg). The stored normal energy is measured
/// relative to a contact at creation, U_n(x) - U_n(X_MAKE), so it is negative for a contact
/// near equilibrium and making a contact at delta = 0 costs nothing.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EnergyLedger {
    /// Translational kinetic energy sum 1/2 m0 v^2.
    pub kinetic_translation_erg: f64,
    /// Rotational kinetic energy sum 1/2 I0 omega^2.
    pub kinetic_rotation_erg: f64,
    /// Stored JKR normal energy, U_n(x) - U_n(X_MAKE) per contact.
    pub stored_normal_erg: f64,
    /// Stored sliding-spring energy 1/2 k_s |zeta|^2.
    pub stored_sliding_erg: f64,
    /// Stored rolling-spring energy 1/2 k_r |xi|^2.
    pub stored_rolling_erg: f64,
    /// Stored twisting-spring energy 1/2 k_t phi^2.
    pub stored_twisting_erg: f64,
    /// Dissipated by rolling friction (pointer corrections).
    pub dissipated_rolling_erg: f64,
    /// Dissipated by sliding friction.
    pub dissipated_sliding_erg: f64,
    /// Dissipated by twisting friction.
    pub dissipated_twisting_erg: f64,
    /// Stored energy of contacts at the moment they broke (normal + springs).
    pub dissipated_breaking_erg: f64,
    /// Work done against the normal damping force.
    pub dissipated_damping_erg: f64,
    /// Work done on the system by the periodic boundary (moving images, velocity shifts of
    /// wrapped monomers).
    pub boundary_work_erg: f64,
}

impl EnergyLedger {
    /// Kinetic energy, translation + rotation.
    pub fn kinetic_erg(&self) -> f64 {
        self.kinetic_translation_erg + self.kinetic_rotation_erg
    }

    /// Stored energy of all channels.
    pub fn stored_erg(&self) -> f64 {
        self.stored_normal_erg
            + self.stored_sliding_erg
            + self.stored_rolling_erg
            + self.stored_twisting_erg
    }

    /// Dissipated energy of all channels.
    pub fn dissipated_erg(&self) -> f64 {
        self.dissipated_rolling_erg
            + self.dissipated_sliding_erg
            + self.dissipated_twisting_erg
            + self.dissipated_breaking_erg
            + self.dissipated_damping_erg
    }

    /// The conserved total: kinetic + stored + dissipated - boundary work.
    pub fn total_erg(&self) -> f64 {
        self.kinetic_erg() + self.stored_erg() + self.dissipated_erg() - self.boundary_work_erg
    }

    /// A magnitude against which energy errors are measured: the sum of the absolute values
    /// of all entries (the total itself can be near zero for bound systems).
    pub fn scale_erg(&self) -> f64 {
        self.kinetic_erg()
            + self.stored_normal_erg.abs()
            + self.stored_sliding_erg
            + self.stored_rolling_erg
            + self.stored_twisting_erg
            + self.dissipated_erg().abs()
            + self.boundary_work_erg.abs()
    }

    /// Relative change of the conserved total since `initial`:
    /// |total - total_initial| / max(scale_initial, scale_now).
    pub fn relative_error_since(&self, initial: &EnergyLedger) -> f64 {
        let scale = initial.scale_erg().max(self.scale_erg());
        if scale > 0.0 {
            (self.total_erg() - initial.total_erg()).abs() / scale
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn totals_add_up_and_error_is_relative() {
        let a = EnergyLedger {
            kinetic_translation_erg: 3.0,
            stored_normal_erg: -1.0,
            dissipated_rolling_erg: 0.5,
            boundary_work_erg: 0.5,
            ..Default::default()
        };
        assert_eq!(a.total_erg(), 2.0);
        assert_eq!(a.scale_erg(), 5.0);
        let mut b = a;
        b.kinetic_translation_erg = 3.05;
        assert!((b.relative_error_since(&a) - 0.05 / 5.05).abs() < 1e-15);
        assert_eq!(
            EnergyLedger::default().relative_error_since(&EnergyLedger::default()),
            0.0
        );
    }
}
