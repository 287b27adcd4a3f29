//! The energy budget of a collision: where the impact kinetic energy went, from the engine's
//! energy ledger at the start and the end (`docs/collisions.md`, "Energy budget").
//!
//! Closure: the parts sum to the impact energy plus the pebbles' initial internal kinetic
//! energy plus the boundary work (zero in open space), up to the ledger's own error.

use glam::DVec3;
use jkr_contact::EnergyLedger;
use serde::{Deserialize, Serialize};

/// The channels the impact energy goes into (each erg, or a fraction of the impact energy).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BudgetParts {
    /// Dissipated by rolling friction.
    pub dissipated_rolling: f64,
    /// Dissipated by sliding friction.
    pub dissipated_sliding: f64,
    /// Dissipated by twisting friction.
    pub dissipated_twisting: f64,
    /// Stored energy of contacts at the moment they broke (normal + springs); making a
    /// contact costs nothing (docs/physics.md §1.6).
    pub dissipated_breaking: f64,
    /// Work done against the normal damping force (zero at k_n = 0).
    pub dissipated_damping: f64,
    /// Change of the stored JKR normal energy: negative when new contacts bind.
    pub stored_normal_change: f64,
    /// Change of the stored sliding + rolling + twisting spring energy.
    pub stored_tangential_change: f64,
    /// Final kinetic energy of the two pebbles' centres of mass, 1/2 m_A V_A^2 + 1/2 m_B V_B^2.
    pub final_kinetic_bulk: f64,
    /// Final kinetic energy about the pebbles' centres of mass (translation + rotation).
    pub final_kinetic_internal: f64,
}

impl BudgetParts {
    /// The sum of all parts.
    pub fn sum(&self) -> f64 {
        self.dissipated_rolling
            + self.dissipated_sliding
            + self.dissipated_twisting
            + self.dissipated_breaking
            + self.dissipated_damping
            + self.stored_normal_change
            + self.stored_tangential_change
            + self.final_kinetic_bulk
            + self.final_kinetic_internal
    }

    fn scaled(&self, f: f64) -> Self {
        Self {
            dissipated_rolling: self.dissipated_rolling * f,
            dissipated_sliding: self.dissipated_sliding * f,
            dissipated_twisting: self.dissipated_twisting * f,
            dissipated_breaking: self.dissipated_breaking * f,
            dissipated_damping: self.dissipated_damping * f,
            stored_normal_change: self.stored_normal_change * f,
            stored_tangential_change: self.stored_tangential_change * f,
            final_kinetic_bulk: self.final_kinetic_bulk * f,
            final_kinetic_internal: self.final_kinetic_internal * f,
        }
    }
}

/// The energy budget of one collision (summary.json `energy_budget`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnergyBudget {
    /// Impact kinetic energy in the centre-of-mass frame, 1/2 mu v0^2 with
    /// mu = m0 N_A N_B / (N_A + N_B).
    pub impact_kinetic_erg: f64,
    /// Kinetic energy the pebbles carried about their own centres of mass at the start
    /// (initial ledger kinetic energy minus the impact energy; ~0 for pebbles at rest).
    pub initial_internal_kinetic_erg: f64,
    /// Work done by the boundary (zero in open space).
    pub boundary_work_erg: f64,
    /// Where the energy went (erg).
    pub parts_erg: BudgetParts,
    /// The same parts over `impact_kinetic_erg`.
    pub parts_fraction: BudgetParts,
    /// sum(parts) - impact - initial internal kinetic - boundary work: the ledger's change of
    /// its conserved total (erg).
    pub closure_error_erg: f64,
    /// `closure_error_erg / impact_kinetic_erg`.
    pub closure_error_fraction: f64,
}

impl EnergyBudget {
    /// The budget between the ledgers `initial` and `fin` of a collision of `n_a` monomers
    /// (the first ones of `velocities_cm_s`, pebble A) against the rest at relative speed
    /// `v0_cm_s`, monomer mass `m0_g`.
    pub fn new(
        initial: &EnergyLedger,
        fin: &EnergyLedger,
        m0_g: f64,
        n_a: usize,
        v0_cm_s: f64,
        velocities_cm_s: &[DVec3],
    ) -> Self {
        let n = velocities_cm_s.len();
        let n_b = n - n_a;
        let mu_g = m0_g * (n_a as f64) * (n_b as f64) / n as f64;
        let impact = 0.5 * mu_g * v0_cm_s * v0_cm_s;
        let bulk = |v: &[DVec3]| {
            if v.is_empty() {
                return 0.0;
            }
            let vc = v.iter().copied().sum::<DVec3>() / v.len() as f64;
            0.5 * m0_g * v.len() as f64 * vc.length_squared()
        };
        let kin_bulk = bulk(&velocities_cm_s[..n_a]) + bulk(&velocities_cm_s[n_a..]);
        let d = |f: f64, i: f64| f - i;
        let tangential =
            |l: &EnergyLedger| l.stored_sliding_erg + l.stored_rolling_erg + l.stored_twisting_erg;
        let parts = BudgetParts {
            dissipated_rolling: d(fin.dissipated_rolling_erg, initial.dissipated_rolling_erg),
            dissipated_sliding: d(fin.dissipated_sliding_erg, initial.dissipated_sliding_erg),
            dissipated_twisting: d(fin.dissipated_twisting_erg, initial.dissipated_twisting_erg),
            dissipated_breaking: d(fin.dissipated_breaking_erg, initial.dissipated_breaking_erg),
            dissipated_damping: d(fin.dissipated_damping_erg, initial.dissipated_damping_erg),
            stored_normal_change: d(fin.stored_normal_erg, initial.stored_normal_erg),
            stored_tangential_change: d(tangential(fin), tangential(initial)),
            final_kinetic_bulk: kin_bulk,
            final_kinetic_internal: fin.kinetic_erg() - kin_bulk,
        };
        let internal0 = initial.kinetic_erg() - impact;
        let work = fin.boundary_work_erg - initial.boundary_work_erg;
        let closure = parts.sum() - impact - internal0 - work;
        Self {
            impact_kinetic_erg: impact,
            initial_internal_kinetic_erg: internal0,
            boundary_work_erg: work,
            parts_erg: parts,
            parts_fraction: parts.scaled(1.0 / impact),
            closure_error_erg: closure,
            closure_error_fraction: closure / impact,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-made ledger pair: every part lands in its channel and the closure is exact
    /// (the ledger's total is conserved by construction).
    #[test]
    fn parts_land_in_their_channels_and_close() {
        let m0 = 2.0;
        // Two monomers per pebble at +-1 cm/s: v0 = 2, mu = m0 2 2 / 4 = 2 g, impact = 4 erg.
        let initial = EnergyLedger {
            kinetic_translation_erg: 0.5 * m0 * 4.0,
            stored_normal_erg: -1.0,
            ..Default::default()
        };
        // At the end: one monomer of each pebble moves at 0.5 cm/s, opposite ways (kinetic
        // 2 x 1/2 m0 0.25 = 0.5 erg; each centre at 0.25 cm/s, bulk 2 x 1/2 (2 m0) 0.0625 =
        // 0.25 erg, internal 0.25); 2.5 erg rolling, 0.25 breaking, binding -0.25, springs
        // +1.0. Total conserved: 4 - 1 = 3 = 0.5 - 1.25 + 1.0 + 2.5 + 0.25.
        let fin_vel = [DVec3::X * 0.5, DVec3::ZERO, -DVec3::X * 0.5, DVec3::ZERO];
        let fin = EnergyLedger {
            kinetic_translation_erg: 0.5,
            stored_normal_erg: -1.25,
            stored_rolling_erg: 1.0,
            dissipated_rolling_erg: 2.5,
            dissipated_breaking_erg: 0.25,
            ..Default::default()
        };
        assert_eq!(fin.total_erg(), initial.total_erg());
        let b = EnergyBudget::new(&initial, &fin, m0, 2, 2.0, &fin_vel);
        assert_eq!(b.impact_kinetic_erg, 4.0);
        assert_eq!(b.initial_internal_kinetic_erg, 0.0);
        assert_eq!(b.parts_erg.dissipated_rolling, 2.5);
        assert_eq!(b.parts_erg.stored_normal_change, -0.25);
        assert_eq!(b.parts_erg.stored_tangential_change, 1.0);
        assert!((b.parts_erg.final_kinetic_bulk - 0.25).abs() < 1e-15);
        assert!((b.parts_erg.final_kinetic_internal - 0.25).abs() < 1e-15);
        assert!((b.parts_fraction.dissipated_rolling - 0.625).abs() < 1e-15);
        assert!((b.parts_fraction.sum() - 1.0).abs() < 1e-15);
        assert!(b.closure_error_erg.abs() < 1e-15);
    }
}
