//! Cost estimates in monomer-steps, printed before a sweep starts (and required to be confirmed
//! with `--yes` when large).
//!
//! Compression: the box side shrinks as L = L0 exp(-C_v t / t_c), so reaching phi from phi0
//! takes (1/3) ln(phi / phi0) / C_v characteristic times, i.e. that over dt_over_tc steps, for
//! every monomer of the cell. phi0 is the BCCA in a box of twice its characteristic radius,
//! with a_g from N = 1.04 (a_g / r0)^1.9 (docs/physics.md Sect. 4). Collisions: both pebbles for at
//! most `max_steps` steps (the stopping rule usually ends them earlier, so this is a bound).

use super::config::SweepConfig;
use super::grid::{Grid, Point};

/// Above this many monomer-steps the sweep measures the engine, prints hours and wants --yes
/// (about an hour at a few million monomer-steps per second; the quick preset is far below).
pub const CONFIRM_MONOMER_STEPS: f64 = 1e10;

/// Default when the engine cannot be measured, monomer-steps per second.
pub const FALLBACK_MSPS: f64 = 2e6;

/// Preparation time step assumed when the config leaves it to aggregate-gen.
pub const PREP_DT_OVER_TC: f64 = 0.05;

/// The estimate for one invocation.
#[derive(Debug, Clone, PartialEq)]
pub struct CostEstimate {
    /// Compression of the pending cells.
    pub compression_monomer_steps: f64,
    /// Upper bound for the pending collisions.
    pub collision_monomer_steps_max: f64,
    /// Pending collisions.
    pub points: usize,
}

impl CostEstimate {
    /// Compression plus the collision bound.
    pub fn total_monomer_steps(&self) -> f64 {
        self.compression_monomer_steps + self.collision_monomer_steps_max
    }

    /// One paragraph for the log; hours from `msps` (monomer-steps per second) when measured.
    pub fn describe(&self, msps: Option<f64>) -> String {
        let total = self.total_monomer_steps();
        let (rate, how) = match msps {
            Some(r) => (r, "measured on this machine"),
            None => (FALLBACK_MSPS, "assumed, not measured"),
        };
        format!(
            "estimated cost: compression {:.2e} monomer-steps + {} collisions at most {:.2e} \
             (step cap) = {:.2e} monomer-steps; at {:.2e} monomer-steps/s ({how}) at most {:.2} h",
            self.compression_monomer_steps,
            self.points,
            self.collision_monomer_steps_max,
            total,
            rate,
            total / rate / 3600.0
        )
    }
}

/// Initial filling factor of a BCCA of `n` monomers in a box of twice its characteristic radius.
pub fn bcca_initial_phi(n: usize) -> f64 {
    let n = n as f64;
    let a_g = (n / 1.04).powf(1.0 / 1.9); // in r0
    let side = 2.0 * (5.0f64 / 3.0).sqrt() * a_g;
    (n * 4.0 / 3.0 * std::f64::consts::PI / side.powi(3)).min(0.5)
}

/// Monomer-steps to compress a cell from `phi_from` to `phi_to`.
pub fn compression_monomer_steps(cfg: &SweepConfig, phi_from: f64, phi_to: f64) -> f64 {
    if phi_to <= phi_from {
        return 0.0;
    }
    let t_over_tc = (phi_to / phi_from).ln() / 3.0 / cfg.pebbles.compression_strain_rate;
    let dt = cfg.pebbles.dt_over_tc.unwrap_or(PREP_DT_OVER_TC);
    cfg.pebbles.cell_monomers as f64 * t_over_tc / dt
}

/// The estimate for compressing, per material, the chain up to the given phi_s (materials
/// whose cells all exist pass none), plus the pending points.
pub fn estimate(
    cfg: &SweepConfig,
    compress_to: &[(usize, f64)],
    pending: &[Point],
) -> CostEstimate {
    let phi0 = bcca_initial_phi(cfg.pebbles.cell_monomers);
    // `+ 0.0`: an empty f64 sum is -0.0, which would print as "-0.00e0".
    let compression = compress_to
        .iter()
        .map(|&(_, phi)| compression_monomer_steps(cfg, phi0, phi))
        .sum::<f64>()
        + 0.0;
    let collisions = pending
        .iter()
        .map(|p| {
            2.0 * Grid::estimated_pebble_monomers(cfg.pebbles.cell_monomers, p.pebble.kind)
                * cfg.collision.max_steps as f64
        })
        .sum::<f64>()
        + 0.0;
    CostEstimate {
        compression_monomer_steps: compression,
        collision_monomer_steps_max: collisions,
        points: pending.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::super::config::ConfigSource;
    use super::*;

    #[test]
    fn paper_needs_confirmation_and_quick_does_not() {
        for (name, big) in [("paper", true), ("quick", false), ("smoke", false)] {
            let cfg = ConfigSource::locate(name).unwrap().parse().unwrap();
            let grid = Grid::new(&cfg);
            let compress: Vec<(usize, f64)> = cfg
                .materials
                .iter()
                .enumerate()
                .map(|(i, m)| (i, *m.phi_s.last().unwrap()))
                .collect();
            let e = estimate(&cfg, &compress, &grid.points);
            assert_eq!(
                e.total_monomer_steps() > CONFIRM_MONOMER_STEPS,
                big,
                "{name}: {e:?}"
            );
        }
    }

    /// Nothing left to do costs +0 (an empty f64 sum is -0.0): no "-0" in the log line.
    #[test]
    fn nothing_pending_costs_positive_zero() {
        let cfg = ConfigSource::locate("smoke").unwrap().parse().unwrap();
        let e = estimate(&cfg, &[], &[]);
        assert!(e.compression_monomer_steps.is_sign_positive(), "{e:?}");
        assert!(e.collision_monomer_steps_max.is_sign_positive(), "{e:?}");
        let line = e.describe(Some(1e7));
        assert!(!line.contains("-0"), "{line}");
    }

    #[test]
    fn initial_phi_of_a_16k_bcca_is_of_order_1e_3() {
        let p = bcca_initial_phi(16384);
        assert!(p > 2e-4 && p < 5e-3, "{p}");
    }
}
