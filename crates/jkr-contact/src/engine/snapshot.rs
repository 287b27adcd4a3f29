//! The engine's exact snapshot: every field that the next steps read, so that an engine
//! restored from it continues bit-identically to the one it was taken from, with or without
//! damping and whatever the rebuild history (docs/formats.md "Engine snapshot").
//!
//! Unlike [`super::State`] (positions, velocities, spins, contacts), it also keeps the pair
//! list as it is (candidate pairs with their last loads, damping forces and dissipation), the
//! per-monomer load sums of the last pass, the displacements since the last rebuild, the
//! energy tallies and the counters. What is derived from these (the CSR index, the pipelined
//! pass's ring) is rebuilt on restoring; scratch that every step rewrites is not kept.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::config::{Boundary, BoxMotion, EngineConfig, EngineError};
use super::pair_list::{Pair, PairList, PairLoad};
use super::particles::{Load, Particles};
use super::periodic::PeriodicBox;
use super::ring::Pipeline;
use super::tallies::{Counters, Tallies};
use super::Engine;
use crate::pair::{self, ContactState};
use crate::Material;

/// Version of the snapshot layout; a snapshot of another version is refused.
pub const SNAPSHOT_FORMAT_VERSION: u32 = 1;

/// One candidate pair of the pair list with its contact state and last loads.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct SnapshotPair {
    i: u32,
    j: u32,
    shift: [i8; 3],
    in_contact: bool,
    n_i: DVec3,
    n_j: DVec3,
    twist_rad: f64,
    force_i: DVec3,
    torque_i: DVec3,
    torque_j: DVec3,
    event_k: f64,
    damping_i: DVec3,
    /// Dissipation since the pair entered the list (rolling, sliding, twisting, breaking; erg).
    dissipated_erg: [f64; 4],
}

/// The complete engine state (see the module documentation): [`Engine::snapshot`] takes it,
/// [`Engine::from_snapshot`] continues from it bit-identically. Serde round-trips it exactly
/// with serde_json's `float_roundtrip` (the workspace's setting).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EngineSnapshot {
    format_version: u32,
    material: Material,
    config: EngineConfig,
    box_side_cm: f64,
    box_rate_cm_s: f64,
    box_motion: BoxMotion,
    positions_cm: Vec<DVec3>,
    velocities_cm_s: Vec<DVec3>,
    angular_velocities_rad_s: Vec<DVec3>,
    /// Per-monomer sums of the last pass: force, damping force, torque.
    monomer_loads: Vec<[DVec3; 3]>,
    /// Displacement of each monomer since the last rebuild (cm).
    displacements_cm: Vec<DVec3>,
    pairs: Vec<SnapshotPair>,
    skin_cm: f64,
    cutoff_cm: f64,
    side_at_rebuild_cm: f64,
    folded_erg: [f64; 4],
    damping_erg: f64,
    boundary_work_erg: f64,
    boundary_sum: f64,
    time_s: f64,
    steps: u64,
    rebuilds: u64,
}

impl EngineSnapshot {
    /// Number of monomers.
    pub fn len(&self) -> usize {
        self.positions_cm.len()
    }

    /// True without monomers.
    pub fn is_empty(&self) -> bool {
        self.positions_cm.is_empty()
    }

    /// Steps the engine had taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulated time the engine had reached (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The monomer material.
    pub fn material(&self) -> &Material {
        &self.material
    }
}

impl Engine {
    /// The complete state (a copy), from which [`Engine::from_snapshot`] continues exactly.
    pub fn snapshot(&self) -> EngineSnapshot {
        let l = &self.list;
        let pairs = l
            .pairs
            .iter()
            .zip(&l.load)
            .zip(&l.damping)
            .zip(&l.dissipated)
            .map(|(((p, q), d), e)| SnapshotPair {
                i: p.i,
                j: p.j,
                shift: p.shift,
                in_contact: p.in_contact,
                n_i: p.state.n_i,
                n_j: p.state.n_j,
                twist_rad: p.state.twist_rad,
                force_i: q.force_i,
                torque_i: q.torque_i,
                torque_j: q.torque_j,
                event_k: q.event_k,
                damping_i: *d,
                dissipated_erg: *e,
            })
            .collect();
        EngineSnapshot {
            format_version: SNAPSHOT_FORMAT_VERSION,
            material: self.material.clone(),
            config: self.config,
            box_side_cm: self.pbox.side_cm,
            box_rate_cm_s: self.pbox.rate_cm_s,
            box_motion: self.pbox.box_motion,
            positions_cm: self.particles.pos.clone(),
            velocities_cm_s: self.particles.vel.clone(),
            angular_velocities_rad_s: self.particles.omega.clone(),
            monomer_loads: self
                .particles
                .load
                .iter()
                .map(|m| [m.force, m.damping, m.torque])
                .collect(),
            displacements_cm: self.particles.scratch.iter().map(|s| s.disp).collect(),
            pairs,
            skin_cm: l.skin_cm,
            cutoff_cm: l.cutoff_cm,
            side_at_rebuild_cm: l.side_at_rebuild_cm,
            folded_erg: self.tally.folded_erg,
            damping_erg: self.tally.damping_erg,
            boundary_work_erg: self.tally.boundary_work_erg,
            boundary_sum: self.tally.boundary_sum,
            time_s: self.count.time_s,
            steps: self.count.steps,
            rebuilds: self.count.rebuilds,
        }
    }

    /// The engine of a snapshot, continuing bit-identically where [`Engine::snapshot`] was
    /// taken. Checks the version, the array lengths, the pair indices and order, and that
    /// the monomer arrays are finite; the physics of the pairs is trusted (it is the engine's).
    pub fn from_snapshot(s: EngineSnapshot) -> Result<Self, EngineError> {
        if s.format_version != SNAPSHOT_FORMAT_VERSION {
            return Err(EngineError::Parameter {
                name: "snapshot format_version",
                value: s.format_version as f64,
                allowed: "1 (this build's snapshot layout)",
            });
        }
        let c = s.material.constants()?;
        let n = s.positions_cm.len();
        for (what, len) in [
            ("velocities", s.velocities_cm_s.len()),
            ("angular_velocities", s.angular_velocities_rad_s.len()),
            ("monomer_loads", s.monomer_loads.len()),
            ("displacements", s.displacements_cm.len()),
        ] {
            if len != n {
                return Err(EngineError::LengthMismatch {
                    what,
                    len,
                    expected: n,
                });
            }
        }
        for (what, v) in [
            ("positions", &s.positions_cm),
            ("velocities", &s.velocities_cm_s),
            ("angular_velocities", &s.angular_velocities_rad_s),
        ] {
            if let Some(index) = v.iter().position(|p| !p.is_finite()) {
                return Err(EngineError::NonFinite { what, index });
            }
        }
        let key = |p: &SnapshotPair| (p.i, p.j, p.shift);
        for (k, p) in s.pairs.iter().enumerate() {
            let sorted = k == 0 || key(&s.pairs[k - 1]) < key(p);
            if !(p.i < p.j && (p.j as usize) < n && sorted) {
                return Err(EngineError::ContactIndex {
                    i: p.i as usize,
                    j: p.j as usize,
                    n,
                });
            }
        }
        let periodic = matches!(s.config.boundary, Boundary::Periodic { .. });
        let mut particles = Particles::new(
            s.positions_cm,
            s.velocities_cm_s,
            s.angular_velocities_rad_s,
        );
        for (m, [force, damping, torque]) in particles.load.iter_mut().zip(&s.monomer_loads) {
            *m = Load {
                force: *force,
                damping: *damping,
                torque: *torque,
            };
        }
        for (sc, d) in particles.scratch.iter_mut().zip(&s.displacements_cm) {
            sc.disp = *d;
        }
        let mut list = PairList::new(s.skin_cm, s.cutoff_cm, s.side_at_rebuild_cm);
        for p in &s.pairs {
            let mut q = Pair::new((p.i, p.j, [0; 3]));
            q.shift = p.shift;
            q.in_contact = p.in_contact;
            q.state = ContactState {
                n_i: p.n_i,
                n_j: p.n_j,
                twist_rad: p.twist_rad,
            };
            list.pairs.push(q);
            list.load.push(PairLoad {
                force_i: p.force_i,
                torque_i: p.torque_i,
                torque_j: p.torque_j,
                event_k: p.event_k,
            });
            list.damping.push(p.damping_i);
            list.dissipated.push(p.dissipated_erg);
        }
        let mut engine = Self {
            material: s.material,
            damping_g_s: pair::damping_coefficient_g_s(&c, s.config.k_n),
            config: s.config,
            pbox: PeriodicBox {
                periodic,
                side_cm: s.box_side_cm,
                rate_cm_s: s.box_rate_cm_s,
                box_motion: s.box_motion,
                min_side_cm: 2.0 * s.cutoff_cm,
            },
            c,
            particles,
            list,
            pipe: Pipeline::new(),
            tally: Tallies {
                folded_erg: s.folded_erg,
                damping_erg: s.damping_erg,
                boundary_work_erg: s.boundary_work_erg,
                boundary_sum: s.boundary_sum,
                chunk_sums: Vec::new(),
            },
            count: Counters {
                time_s: s.time_s,
                steps: s.steps,
                rebuilds: s.rebuilds,
                // Path counts are test diagnostics (`test_hooks.rs`), not state: they restart.
                parallel_searches: 0,
                ring_passes: 0,
            },
        };
        engine.index_pairs();
        Ok(engine)
    }
}
