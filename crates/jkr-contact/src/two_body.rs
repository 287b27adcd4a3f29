//! Two-monomer collision experiments (the `jkr-contact pair` command and its tests).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::engine::{Boundary, Engine, EngineConfig, EngineError, State};
use crate::{EnergyLedger, Material};

/// Parameters of a two-monomer collision.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairCollision {
    /// Relative approach speed (cm/s), > 0.
    pub v_rel_cm_s: f64,
    /// Damping coefficient k_n.
    pub k_n: f64,
    /// Time step in units of t_c.
    pub dt_over_tc: f64,
    /// Offset of the centres perpendicular to the approach, in units of r0 (0 = head-on).
    pub impact_parameter_over_r0: f64,
}

impl PairCollision {
    /// A head-on, undamped collision at the default time step.
    pub fn head_on(v_rel_cm_s: f64) -> Self {
        Self {
            v_rel_cm_s,
            k_n: 0.0,
            dt_over_tc: crate::engine::DEFAULT_DT_OVER_TC,
            impact_parameter_over_r0: 0.0,
        }
    }
}

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// The monomers are still in contact at the end.
    Stick,
    /// The contact was made and broken.
    Bounce,
    /// The monomers never touched.
    Miss,
}

/// Result of a two-monomer collision.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairCollisionResult {
    /// The parameters.
    pub params: PairCollision,
    /// Stick, bounce or miss.
    pub outcome: Outcome,
    /// Relative speed |v_2 - v_1| at the end (after separation for a bounce).
    pub v_rel_after_cm_s: f64,
    /// Steps simulated.
    pub steps: u64,
    /// Simulated time (s).
    pub time_s: f64,
    /// Ledger at the start.
    pub ledger_initial: EnergyLedger,
    /// Ledger at the end.
    pub ledger: EnergyLedger,
    /// |change of the conserved ledger total| / max(ledger scale at start and end, E_break).
    pub relative_energy_error: f64,
}

/// Validates the collision parameters (named errors, no panics).
fn check(p: &PairCollision) -> Result<(), EngineError> {
    if !(p.v_rel_cm_s.is_finite() && p.v_rel_cm_s > 0.0) {
        return Err(EngineError::Parameter {
            name: "v_rel_cm_s",
            value: p.v_rel_cm_s,
            allowed: "finite and > 0",
        });
    }
    if !(p.impact_parameter_over_r0.is_finite() && p.impact_parameter_over_r0 >= 0.0) {
        return Err(EngineError::Parameter {
            name: "impact_parameter_over_r0",
            value: p.impact_parameter_over_r0,
            allowed: "finite and >= 0",
        });
    }
    if !(p.dt_over_tc.is_finite()
        && p.dt_over_tc > 0.0
        && p.dt_over_tc <= crate::engine::MAX_DT_OVER_TC)
    {
        return Err(EngineError::Parameter {
            name: "dt_over_tc",
            value: p.dt_over_tc,
            allowed: "in (0, 0.3] (the engine's stability limit)",
        });
    }
    Ok(())
}

/// Runs two monomers into each other along x with velocities +-v/2 and centre offset b r0
/// along y, starting just before touching. A contact still present 1000 t_c after it was
/// made counts as sticking.
pub fn run_pair_collision(
    material: &Material,
    params: PairCollision,
) -> Result<PairCollisionResult, EngineError> {
    check(&params)?;
    let c = material.constants()?;
    crate::limits::check_relative_speed("v_rel_cm_s", params.v_rel_cm_s, &c, params.dt_over_tc)?;
    let config = EngineConfig {
        dt_s: params.dt_over_tc * c.t_c_s,
        k_n: params.k_n,
        boundary: Boundary::Open,
    };
    let v = params.v_rel_cm_s;
    let b = params.impact_parameter_over_r0 * c.r0_cm;
    // Gap small enough that slow pairs touch within ~2 t_c, at most 0.01 r0.
    let gap = (2.0 * v * c.t_c_s).min(0.01 * c.r0_cm);
    let dist = 2.0 * c.r0_cm + gap;
    let dx = if b < dist {
        (dist * dist - b * b).sqrt()
    } else {
        dist
    };
    let positions = vec![
        DVec3::new(-0.5 * dx, -0.5 * b, 0.0),
        DVec3::new(0.5 * dx, 0.5 * b, 0.0),
    ];
    let velocities = vec![
        DVec3::new(0.5 * v, 0.0, 0.0),
        DVec3::new(-0.5 * v, 0.0, 0.0),
    ];
    let mut engine = Engine::new(
        material,
        State {
            positions_cm: positions,
            velocities_cm_s: velocities,
            angular_velocities_rad_s: vec![DVec3::ZERO; 2],
            contacts: vec![],
        },
        config,
    )?;
    let ledger_initial = engine.ledger();
    let stick_time_s = 1000.0 * c.t_c_s;
    let approach_time_s = dx / v + 100.0 * c.t_c_s;
    let mut made_at: Option<f64> = (engine.contact_count() > 0).then_some(0.0);
    let mut outcome = Outcome::Miss;
    loop {
        engine.step();
        let t = engine.time_s();
        let touching = engine.contact_count() > 0;
        match made_at {
            None if touching => made_at = Some(t),
            None if t > approach_time_s => break,
            Some(_) if !touching => {
                outcome = Outcome::Bounce;
                break;
            }
            Some(t0) if t - t0 > stick_time_s => {
                outcome = Outcome::Stick;
                break;
            }
            _ => {}
        }
    }
    let vel = engine.velocities();
    let ledger = engine.ledger();
    Ok(PairCollisionResult {
        params,
        outcome,
        v_rel_after_cm_s: (vel[1] - vel[0]).length(),
        steps: engine.steps(),
        time_s: engine.time_s(),
        // The pair's energies can pass near zero (turning points); measure against the larger
        // of the ledger scale and E_break, the depth of the bonded well.
        relative_energy_error: (ledger.total_erg() - ledger_initial.total_erg()).abs()
            / ledger_initial
                .scale_erg()
                .max(ledger.scale_erg())
                .max(c.e_break_erg),
        ledger_initial,
        ledger,
    })
}
