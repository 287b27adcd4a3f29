//! The particle engine: identical monomers interacting through [`crate::pair`], integrated
//! with velocity Verlet for translation and rotation, in open space or a periodic cubic box
//! whose side may change with time (moving-image method, physics.md §3.1 option A).
//!
//! Determinism: per-contact forces are computed in parallel into per-contact slots, then
//! summed per monomer in a fixed order (a particle -> contacts CSR list built with the pair
//! list); all scalar reductions use fixed chunks summed in order. Results are therefore
//! bit-identical for any number of rayon threads.
//!
//! Parallel passes (`par_pieces`): contiguous pieces; on two threads taken from both ends
//! of the pass until the threads meet (each keeps one contiguous range, the meeting point
//! follows their speed), on other thread counts split the way rayon splits a
//! `par_chunks_mut` loop. Either way a thread that is done waits for the other's last piece
//! spinning instead of asleep: each step has two or three such passes, and waking a
//! sleeping thread took 40-100 us per pass on the development VM. Without damping, `run`
//! fuses each second half kick with the next first half kick (two passes per step).
//!
//! Step loop without allocation except in a pair-list rebuild, which happens only when some
//! monomer moved more than half the skin since the last build (the rebuild's merge and search
//! buffers are released afterwards, halving the memory held between rebuilds).

mod config;
mod neighbors;
mod state;

use glam::{DQuat, DVec3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

pub use config::{
    Boundary, BoxMotion, ContactRecord, EngineConfig, EngineError, DEFAULT_DT_OVER_TC,
    MAX_DT_OVER_TC, MAX_INITIAL_OVERLAP_OVER_DELTA0,
};
use neighbors::{NeighborSearch, PairKey};
pub use state::{State, StateFile};

use crate::pair::{self, ContactState};
use crate::{EnergyLedger, Material, MaterialConstants};

/// Systems smaller than this run their loops serially (rayon dispatch costs microseconds).
/// Serial and parallel paths give bit-identical results.
const PAR_MIN_ITEMS: usize = 2048;
/// Minimum items per rayon task.
const PAR_MIN_LEN: usize = 512;
/// Monomers per task of the per-monomer passes.
const MONOMER_CHUNK: usize = 512;
/// Pairs per task of the pair pass.
const PAIR_CHUNK: usize = 256;
/// Monomers per block of the one-thread pipelined step (`pipelined_pair_and_kick_pass`):
/// a block's state and pair records (~1 MB) stay in L2 between its pairs and its kicks.
const PIPELINE_MONOMERS: usize = 2048;
/// Pairs per block of the staged pair update (`update_pair_block`); divides `PAIR_CHUNK`.
const PAIR_BLOCK: usize = 8;
/// Fixed chunk of the deterministic sums.
const SUM_CHUNK: usize = 2048;
/// The pipelined pass keeps the pair loads in a ring ([`ring_layout`]) from this many
/// candidate pairs on (5 MB of loads, more than twice the 2 MiB L2 of the development
/// machine): at 64 000-137 000 monomers (100 000-213 000 pairs) the ring took 0.90-0.95 of
/// the time per step in most in-process comparisons (medians 0.99-1.07 in three of seven),
/// though it costs 72 instructions per monomer-step more (1087 -> 1159: the marking and
/// saving of the contacts that may break, the wrapped blocks); at 16 000
/// (25 000 pairs, 2 MB) a ring bought nothing measurable (docs/performance.md, issue 8,
/// seventh round).
const RING_MIN_PAIRS: usize = 1 << 16;
/// Skin of the pair list in units of r0 (at least 4 delta_c, see `Engine::new`).
const SKIN_OVER_R0: f64 = 0.1;

/// Channels of the per-pair dissipation accumulators.
const D_ROLL: usize = 0;
const D_SLIDE: usize = 1;
const D_TWIST: usize = 2;
const D_BREAK: usize = 3;

/// One candidate pair of the pair list (closer than 2 r0 + skin at the last rebuild),
/// with its contact state if the two monomers are in contact.
///
/// 72 bytes: the contact flag and the image shift share the word of i and j (an
/// `Option<ContactState>` adds an 8-byte tag, and i32 shifts 12 bytes: 88 in all), and the
/// saved-load index fills the word before the state; the pair pass reads and writes every
/// record once per step.
#[derive(Debug, Clone, Copy)]
struct Pair {
    i: u32,
    j: u32,
    /// Image of j: x_j + shift L. Positions are wrapped into [0, L) and a candidate pair is
    /// shorter than L/2 (the box is at least two cutoffs), so the neighbour search gives -1,
    /// 0 or 1; wraps keep a pair's image, and only a contact kept across a large jump of the
    /// side (`set_box_side`, whose per-monomer wrap is an i8 too) can carry more.
    shift: [i8; 3],
    in_contact: bool,
    /// 1 + the index in `Engine::saved_loads` of this contact's last loads when the
    /// pipelined pass found that it may break in the coming step (its break correction reads
    /// them, and the pipelined pass keeps the pair loads only in a ring), `MARKED` between
    /// the pass that marks it and the saving, 0 otherwise. Read only by the pipelined pass,
    /// cleared by every pair pass.
    saved: u32,
    /// The contact state; meaningless unless `in_contact`.
    state: ContactState,
}

const _: () = assert!(std::mem::size_of::<Pair>() == 72);

/// `Pair::saved` of a contact the pass marked as possibly breaking in the next step.
const MARKED: u32 = u32::MAX;

impl Pair {
    fn new((i, j, shift): PairKey) -> Self {
        debug_assert!(shift.iter().all(|s| (-1..=1).contains(s)));
        Self {
            i,
            j,
            shift: shift.map(|s| s as i8),
            in_contact: false,
            saved: 0,
            state: ContactState::fresh(DVec3::X),
        }
    }

    fn key(&self) -> PairKey {
        (self.i, self.j, self.shift_i32())
    }

    fn shift_i32(&self) -> [i32; 3] {
        self.shift.map(i32::from)
    }

    #[inline(always)]
    fn contact(&self) -> Option<&ContactState> {
        self.in_contact.then_some(&self.state)
    }

    #[inline(always)]
    fn contact_mut(&mut self) -> Option<&mut ContactState> {
        self.in_contact.then_some(&mut self.state)
    }

    fn set_contact(&mut self, st: Option<ContactState>) {
        self.in_contact = st.is_some();
        if let Some(st) = st {
            self.state = st;
        }
    }
}

/// Forces of one pair at the last evaluation.
///
/// Make/break timing correction (see `update_pair_block`): `event_k` = tau - dt/2 is nonzero in the
/// step that made or broke the contact. Made (the pair has a contact): the loads are the
/// contact's and i gets the extra impulse k (force_i + damping_i) (j its negative). Broken
/// (no contact): the entry carries the last loads of the contact, which exert no force any
/// more, only the impulses k (force_i + damping_i) on i (negative on j) and the angular
/// impulses k torque_i and k torque_j, applied in the second half kick of that step.
#[derive(Debug, Clone, Copy, Default)]
struct PairLoad {
    /// Conservative force on i (JKR normal + sliding); j gets its negative. (The damping
    /// force on i is in the parallel `Engine::pair_damping`, untouched when k_n = 0.)
    force_i: DVec3,
    torque_i: DVec3,
    torque_j: DVec3,
    /// tau - dt/2 of this step's make/break event, 0 without one.
    event_k: f64,
}

/// Per-monomer sums of the pair loads.
#[derive(Debug, Clone, Copy, Default)]
struct Load {
    force: DVec3,
    damping: DVec3,
    torque: DVec3,
}

/// Per-monomer scratch of one step that every run needs.
#[derive(Debug, Clone, Copy)]
struct Scratch {
    /// Rotation of the monomer over the step.
    rot: DQuat,
    /// Displacement since the last pair-list rebuild.
    disp: DVec3,
}

impl Default for Scratch {
    fn default() -> Self {
        Self {
            rot: DQuat::IDENTITY,
            disp: DVec3::ZERO,
        }
    }
}

/// Per-monomer scratch of one step that only periodic or damped runs read; an open run
/// without damping neither reads nor writes it (24 bytes per monomer and step less traffic).
#[derive(Debug, Clone, Copy, Default)]
struct StepAux {
    /// Wrap of this step: x_new = x_old + wrap L.
    wrap: [i8; 3],
    /// Work done against damping during this step's kicks (erg).
    damping_work: f64,
    /// Kinetic energy change from the velocity shift of a wrap (erg).
    wrap_ke: f64,
}

/// Read-only data of the pair pass.
struct PairCtx<'a> {
    c: &'a MaterialConstants,
    pos: &'a [DVec3],
    vel: &'a [DVec3],
    omega: &'a [DVec3],
    scratch: &'a [Scratch],
    side_cm: f64,
    rate_cm_s: f64,
    dt_s: f64,
    damping_g_s: f64,
    /// Last loads of the contacts that break in this step, indexed by `Pair::saved`, in
    /// the pipelined pass (whose ring does not keep the last step's loads); empty in the
    /// other passes, which keep every pair's loads from one step to the next.
    saved: &'a [PairLoad],
    /// Contacts farther apart than this (cm) after the pass may break in the next step: the
    /// pass marks them (`MARKED`) for the pipelined pass to save their loads; infinite in
    /// the other passes.
    mark_d: f64,
}

/// The [`PairCtx`] of engine `$e` for a step of `$dt` seconds. A macro rather than a method:
/// it borrows only the fields it names, so the pair arrays can be borrowed mutably beside it.
macro_rules! pair_ctx {
    ($e:expr, $dt:expr) => {
        pair_ctx!($e, $dt, &[], f64::INFINITY)
    };
    ($e:expr, $dt:expr, $saved:expr, $mark_d:expr) => {
        PairCtx {
            c: &$e.c,
            pos: &$e.pos,
            vel: &$e.vel,
            omega: &$e.omega,
            scratch: &$e.scratch,
            side_cm: $e.side_cm,
            rate_cm_s: $e.image_rate_cm_s(),
            dt_s: $dt,
            damping_g_s: $e.damping_g_s,
            saved: $saved,
            mark_d: $mark_d,
        }
    };
}

/// The pair loads as the per-monomer sums read them: each monomer's CSR entries
/// `(pair << 2) | far << 1 | is_j` (in pair order, fixed whatever the thread count), the
/// loads (pair p at `load[p & mask]`: the whole array with `mask` = `usize::MAX`, or the
/// pipelined pass's ring; a far pair at `far[p]`), the damping forces and the pairs' contact
/// flags.
struct PairLoads<'a> {
    csr_start: &'a [u32],
    csr: &'a [u32],
    mask: usize,
    load: &'a [PairLoad],
    /// Where the pairs with the far bit in their CSR entry keep their loads: `pair_load`.
    far: &'a [PairLoad],
    damping: &'a [DVec3],
    pairs: &'a [Pair],
}

/// The [`PairLoads`] of engine `$e` (a macro for the same reason as [`pair_ctx!`]).
macro_rules! pair_loads {
    ($e:expr) => {
        PairLoads {
            csr_start: &$e.csr_start,
            csr: &$e.csr,
            mask: usize::MAX,
            load: &$e.pair_load,
            far: &$e.pair_load,
            damping: &$e.pair_damping,
            pairs: &$e.pairs,
        }
    };
}

/// The particle engine. See the crate documentation for an example.
#[derive(Debug)]
pub struct Engine {
    material: Material,
    c: MaterialConstants,
    config: EngineConfig,
    damping_g_s: f64,
    periodic: bool,
    side_cm: f64,
    rate_cm_s: f64,
    box_motion: BoxMotion,
    side_at_rebuild_cm: f64,
    skin_cm: f64,
    cutoff_cm: f64,
    min_side_cm: f64,
    pos: Vec<DVec3>,
    vel: Vec<DVec3>,
    omega: Vec<DVec3>,
    load: Vec<Load>,
    scratch: Vec<Scratch>,
    aux: Vec<StepAux>,
    pairs: Vec<Pair>,
    pairs_spare: Vec<Pair>,
    pair_keys: Vec<PairKey>,
    pair_load: Vec<PairLoad>,
    pair_load_spare: Vec<PairLoad>,
    /// The pipelined pass's pair loads: pair p at `ring[p & (ring.len() - 1)]`, a power of
    /// two of entries that covers all but the far pairs from their write to the kick of their
    /// second monomer (`ring_layout`); empty below `ring_min_pairs` pairs or when it would
    /// not be much smaller than the pair list, and the pass then writes `pair_load`.
    ring: Vec<PairLoad>,
    /// Last loads of the contacts that may break in the coming step (`Pair::saved`), saved
    /// by the pipelined pass (`saved_next`: the contacts it marks and those of monomers that
    /// drift past the bound) and read by the next step's pass.
    saved_loads: Vec<PairLoad>,
    saved_next: Vec<PairLoad>,
    /// Monomers of the current block whose drift exceeded `dx_bound2` (pipelined pass).
    over_bound: Vec<u32>,
    /// Pairs to flag with their saved-load index (pipelined pass).
    to_flag: Vec<(u32, u32)>,
    /// Bound on the squared drift |dx|^2 of any monomer in the coming pipelined pass.
    dx_bound2: f64,
    /// `dx_bound2` is this factor squared times the last step's largest |dx|^2: 2. Any value
    /// gives the same results (a smaller one saves more contacts at the kicks, a larger one
    /// marks more in the pass); a field so that tests can push either way.
    drift_bound_factor: f64,
    /// Pairs the ring does not cover (`ring_layout`): the pipelined pass copies their loads
    /// to `pair_load`, and their CSR entries carry the far bit.
    far_pairs: Vec<u32>,
    /// The smallest pair list that gets a ring ([`RING_MIN_PAIRS`]; a field so that tests
    /// can give small systems one).
    ring_min_pairs: usize,
    /// Damping force on i of each pair (j gets its negative), aligned with `pair_load`.
    pair_damping: Vec<DVec3>,
    pair_damping_spare: Vec<DVec3>,
    /// Energy dissipated by each pair (rolling, sliding, twisting, breaking) since it entered
    /// the pair list, aligned with `pairs`; folded into `folded_erg` when it leaves. Apart
    /// from `pairs` because it is written only at plastic corrections and breaks: the pair
    /// pass streams 88 instead of 120 bytes of pair state per pair.
    pair_dissipated: Vec<[f64; 4]>,
    pair_dissipated_spare: Vec<[f64; 4]>,
    perm: Vec<u32>,
    csr_start: Vec<u32>,
    csr: Vec<u32>,
    search: NeighborSearch,
    chunk_sums: Vec<f64>,
    /// Dissipation folded from pairs that left the pair list (rolling, sliding, twisting, breaking).
    folded_erg: [f64; 4],
    damping_erg: f64,
    boundary_work_erg: f64,
    boundary_sum: f64,
    time_s: f64,
    steps: u64,
    rebuilds: u64,
}

impl Engine {
    /// Builds an engine for identical monomers of `material`.
    ///
    /// `contacts` carries existing contacts with their history; pairs that touch
    /// (delta >= 0) but are not listed become fresh contacts. Periodic positions outside
    /// [0, L) are wrapped (with the contacts' shifts adjusted).
    pub(crate) fn from_parts(
        material: &Material,
        positions: Vec<DVec3>,
        velocities: Vec<DVec3>,
        angular_velocities: Vec<DVec3>,
        contacts: Vec<ContactRecord>,
        config: EngineConfig,
    ) -> Result<Self, EngineError> {
        let c = material.constants()?;
        let max_dt = MAX_DT_OVER_TC * c.t_c_s;
        if !(config.dt_s > 0.0 && config.dt_s <= max_dt) {
            return Err(EngineError::TimeStep {
                dt_s: config.dt_s,
                max_s: max_dt,
            });
        }
        check_k_n(config.k_n)?;
        let n = positions.len();
        for (what, v) in [
            ("velocities", &velocities),
            ("angular_velocities", &angular_velocities),
        ] {
            if v.len() != n {
                return Err(EngineError::LengthMismatch {
                    what,
                    len: v.len(),
                    expected: n,
                });
            }
        }
        for (what, v) in [
            ("positions", &positions),
            ("velocities", &velocities),
            ("angular_velocities", &angular_velocities),
        ] {
            if let Some(index) = v.iter().position(|p| !p.is_finite()) {
                return Err(EngineError::NonFinite { what, index });
            }
        }
        let skin_cm = (SKIN_OVER_R0 * c.r0_cm).max(4.0 * c.delta_c_cm);
        let cutoff_cm = 2.0 * c.r0_cm + skin_cm;
        let min_side_cm = 2.0 * cutoff_cm;
        let (periodic, side_cm) = match config.boundary {
            Boundary::Open => (false, 0.0),
            Boundary::Periodic { side_cm } => {
                if !(side_cm.is_finite() && side_cm >= min_side_cm) {
                    return Err(EngineError::BoxSide {
                        side_cm,
                        min_cm: min_side_cm,
                    });
                }
                (true, side_cm)
            }
        };
        let mut engine = Self {
            material: material.clone(),
            damping_g_s: pair::damping_coefficient_g_s(&c, config.k_n),
            c,
            config,
            periodic,
            side_cm,
            rate_cm_s: 0.0,
            box_motion: BoxMotion::MovingImages,
            side_at_rebuild_cm: side_cm,
            skin_cm,
            cutoff_cm,
            min_side_cm,
            pos: positions,
            vel: velocities,
            omega: angular_velocities,
            load: vec![Load::default(); n],
            scratch: vec![Scratch::default(); n],
            aux: vec![StepAux::default(); n],
            pairs: Vec::new(),
            pairs_spare: Vec::new(),
            pair_keys: Vec::new(),
            pair_load: Vec::new(),
            pair_load_spare: Vec::new(),
            ring: Vec::new(),
            saved_loads: Vec::new(),
            saved_next: Vec::new(),
            over_bound: Vec::new(),
            to_flag: Vec::new(),
            dx_bound2: f64::INFINITY,
            drift_bound_factor: 2.0,
            far_pairs: Vec::new(),
            ring_min_pairs: RING_MIN_PAIRS,
            pair_damping: Vec::new(),
            pair_damping_spare: Vec::new(),
            pair_dissipated: Vec::new(),
            pair_dissipated_spare: Vec::new(),
            perm: Vec::new(),
            csr_start: Vec::new(),
            csr: Vec::new(),
            search: NeighborSearch::default(),
            chunk_sums: Vec::new(),
            folded_erg: [0.0; 4],
            damping_erg: 0.0,
            boundary_work_erg: 0.0,
            boundary_sum: 0.0,
            time_s: 0.0,
            steps: 0,
            rebuilds: 0,
        };
        let mut records = engine.normalised_records(contacts)?;
        if periodic {
            // Wrap into [0, L) and re-express the records' shifts (x_new = x + w L).
            for k in 0..n {
                let mut w = [0i32; 3];
                for (a, wa) in w.iter_mut().enumerate() {
                    let f = (engine.pos[k][a] / side_cm).floor();
                    if f != 0.0 {
                        engine.pos[k][a] -= f * side_cm;
                        // Rounding can land exactly on L.
                        if engine.pos[k][a] >= side_cm {
                            engine.pos[k][a] -= side_cm;
                        }
                        if engine.pos[k][a] < 0.0 {
                            engine.pos[k][a] = 0.0;
                        }
                        *wa = -(f as i32);
                    }
                }
                engine.aux[k].wrap = [w[0] as i8, w[1] as i8, w[2] as i8];
            }
            for r in &mut records {
                let (wi, wj) = (engine.aux[r.i].wrap, engine.aux[r.j].wrap);
                for a in 0..3 {
                    r.shift[a] += wi[a] as i32 - wj[a] as i32;
                }
            }
        }
        engine.rebuild_pair_list();
        engine.insert_contacts(&records)?;
        engine.create_touching_contacts()?;
        engine.evaluate_initial_loads();
        Ok(engine)
    }

    /// Validates the records and orders them as i < j, sorted by (i, j, shift).
    fn normalised_records(
        &self,
        contacts: Vec<ContactRecord>,
    ) -> Result<Vec<ContactRecord>, EngineError> {
        let n = self.pos.len();
        let mut out = Vec::with_capacity(contacts.len());
        for r in contacts {
            if r.i >= n || r.j >= n || r.i == r.j {
                return Err(EngineError::ContactIndex { i: r.i, j: r.j, n });
            }
            let unit = |v: DVec3| v.is_finite() && (v.length() - 1.0).abs() <= 1e-6;
            if !(unit(r.n_i) && unit(r.n_j) && r.twist_rad.is_finite()) {
                return Err(EngineError::ContactPointer { i: r.i, j: r.j });
            }
            // Accepted pointers may be off unit by up to 1e-6; the pair pass renormalises
            // only to first order (`rotate_pointer`), so those beyond 1e-8 are made unit here.
            let renormalised = |n: DVec3| {
                if (n.length_squared() - 1.0).abs() < 1e-8 {
                    n
                } else {
                    n.normalize()
                }
            };
            let r = ContactRecord {
                n_i: renormalised(r.n_i),
                n_j: renormalised(r.n_j),
                ..r
            };
            let r = if r.i < r.j {
                r
            } else {
                // Swapping the ends: e -> -e and omega_i - omega_j flips, so phi_t is unchanged.
                ContactRecord {
                    i: r.j,
                    j: r.i,
                    shift: [-r.shift[0], -r.shift[1], -r.shift[2]],
                    n_i: r.n_j,
                    n_j: r.n_i,
                    twist_rad: r.twist_rad,
                }
            };
            if !self.periodic && r.shift != [0; 3] {
                return Err(EngineError::ContactIndex { i: r.i, j: r.j, n });
            }
            out.push(r);
        }
        out.sort_unstable_by_key(|r| (r.i, r.j, r.shift));
        for w in out.windows(2) {
            if (w[0].i, w[0].j, w[0].shift) == (w[1].i, w[1].j, w[1].shift) {
                return Err(EngineError::DuplicateContact {
                    i: w[0].i,
                    j: w[0].j,
                    shift: w[0].shift,
                });
            }
        }
        Ok(out)
    }

    fn shift_vec(&self, s: [i32; 3]) -> DVec3 {
        DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64) * self.side_cm
    }

    fn separation(&self, i: usize, j: usize, shift: [i32; 3]) -> DVec3 {
        self.pos[j] + self.shift_vec(shift) - self.pos[i]
    }

    fn insert_contacts(&mut self, records: &[ContactRecord]) -> Result<(), EngineError> {
        for r in records {
            let delta = 2.0 * self.c.r0_cm - self.separation(r.i, r.j, r.shift).length();
            // A contact exported at the break point may come back a rounding error beyond it
            // (unwrapped or rotated copies): accept 1e-6 delta_c of slack; it breaks in the
            // first step.
            if delta.is_nan() || delta < -self.c.delta_c_cm * (1.0 + 1e-6) {
                return Err(EngineError::ContactTooFar {
                    i: r.i,
                    j: r.j,
                    delta_cm: delta,
                    min_cm: -self.c.delta_c_cm,
                });
            }
            self.check_overlap(r.i, r.j, delta)?;
            let key = (r.i as u32, r.j as u32, r.shift);
            let k = self
                .pairs
                .binary_search_by_key(&key, Pair::key)
                .map_err(|_| EngineError::ContactTooFar {
                    i: r.i,
                    j: r.j,
                    delta_cm: delta,
                    min_cm: -self.c.delta_c_cm,
                })?;
            self.pairs[k].set_contact(Some(ContactState {
                n_i: r.n_i,
                n_j: r.n_j,
                twist_rad: r.twist_rad,
            }));
        }
        Ok(())
    }

    fn check_overlap(&self, i: usize, j: usize, delta_cm: f64) -> Result<(), EngineError> {
        let max_cm = MAX_INITIAL_OVERLAP_OVER_DELTA0 * self.c.delta_0_cm;
        if delta_cm > max_cm {
            return Err(EngineError::Overlap {
                i,
                j,
                delta_cm,
                max_cm,
            });
        }
        Ok(())
    }

    fn create_touching_contacts(&mut self) -> Result<(), EngineError> {
        for k in 0..self.pairs.len() {
            let p = self.pairs[k];
            let r = self.separation(p.i as usize, p.j as usize, p.shift_i32());
            let d = r.length();
            let delta = 2.0 * self.c.r0_cm - d;
            self.check_overlap(p.i as usize, p.j as usize, delta)?;
            if !p.in_contact && delta >= 0.0 {
                self.pairs[k].set_contact(Some(ContactState::fresh(r / d)));
            }
        }
        Ok(())
    }

    /// Forces of the initial state: a pure function of positions, velocities and contact
    /// states (no pointer update), so that an engine rebuilt from exported records resumes
    /// bit-identically (with k_n = 0; with damping the first force uses v instead of v(t-dt/2)).
    fn evaluate_initial_loads(&mut self) {
        let ctx = pair_ctx!(self, self.config.dt_s);
        for ((p, out), damp) in self
            .pairs
            .iter()
            .zip(self.pair_load.iter_mut())
            .zip(self.pair_damping.iter_mut())
        {
            // The same arithmetic as the pair pass (bit-identical restarts).
            (*out, *damp) = match p.contact().copied() {
                Some(st) => {
                    let r = separation_of(&ctx, p);
                    let d = r.length_squared().sqrt();
                    let inv_d = 1.0 / d;
                    let e = r * inv_d;
                    let (i, j) = (p.i as usize, p.j as usize);
                    let load = evaluate(ctx.c, &st, e, d, inv_d, &st.spring_parts(ctx.c, e));
                    (load, damping_force(&ctx, i, j, p.shift, e))
                }
                None => (PairLoad::default(), DVec3::ZERO),
            };
        }
        self.accumulate_loads();
        self.boundary_sum = self.sum_boundary();
    }

    // ------------------------------------------------------------------ pair list

    /// Rebuilds the candidate pair list (pairs closer than 2 r0 + skin), keeping the state of
    /// existing pairs and every active contact, and the particle -> pair CSR list.
    fn rebuild_pair_list(&mut self) {
        let side = self.periodic.then_some(self.side_cm);
        self.search
            .find_pairs(&self.pos, side, self.cutoff_cm, &mut self.pair_keys);
        // Old pairs must be sorted for the merge, together with their last loads (the
        // break-timing correction of the coming pair pass reads them). Wraps can change
        // shifts and hence the order: co-sort through a reused permutation buffer.
        if !self.pairs.windows(2).all(|w| w[0].key() < w[1].key()) {
            self.perm.clear();
            self.perm.extend(0..self.pairs.len() as u32);
            let pairs = &self.pairs;
            self.perm.sort_unstable_by_key(|&k| pairs[k as usize].key());
            self.pairs_spare.clear();
            self.pair_load_spare.clear();
            self.pair_damping_spare.clear();
            self.pair_dissipated_spare.clear();
            for &k in &self.perm {
                self.pairs_spare.push(self.pairs[k as usize]);
                self.pair_load_spare.push(self.pair_load[k as usize]);
                self.pair_damping_spare.push(self.pair_damping[k as usize]);
                self.pair_dissipated_spare
                    .push(self.pair_dissipated[k as usize]);
            }
            std::mem::swap(&mut self.pairs, &mut self.pairs_spare);
            std::mem::swap(&mut self.pair_load, &mut self.pair_load_spare);
            std::mem::swap(&mut self.pair_damping, &mut self.pair_damping_spare);
            std::mem::swap(&mut self.pair_dissipated, &mut self.pair_dissipated_spare);
        }
        self.pairs_spare.clear();
        self.pair_load_spare.clear();
        // Exact capacity for the usual case (every old pair still a candidate).
        self.pairs_spare.reserve_exact(self.pair_keys.len());
        self.pair_load_spare.reserve_exact(self.pair_keys.len());
        self.pair_damping_spare.clear();
        self.pair_damping_spare.reserve_exact(self.pair_keys.len());
        self.pair_dissipated_spare.clear();
        self.pair_dissipated_spare
            .reserve_exact(self.pair_keys.len());
        let (mut a, mut b) = (0usize, 0usize);
        let (old, new) = (&self.pairs, &self.pair_keys);
        while a < old.len() || b < new.len() {
            let take_old = match (old.get(a), new.get(b)) {
                (Some(o), Some(k)) => o.key().cmp(k),
                (Some(_), None) => std::cmp::Ordering::Less,
                (None, Some(_)) => std::cmp::Ordering::Greater,
                (None, None) => unreachable!(),
            };
            match take_old {
                std::cmp::Ordering::Equal => {
                    self.pairs_spare.push(old[a]);
                    self.pair_load_spare.push(self.pair_load[a]);
                    self.pair_damping_spare.push(self.pair_damping[a]);
                    self.pair_dissipated_spare.push(self.pair_dissipated[a]);
                    a += 1;
                    b += 1;
                }
                std::cmp::Ordering::Less => {
                    // A pair that left the cutoff: keep it if still in contact (cannot happen
                    // while skin > delta_c, kept for robustness), else fold its tallies.
                    let o = old[a];
                    if o.in_contact {
                        self.pairs_spare.push(o);
                        self.pair_load_spare.push(self.pair_load[a]);
                        self.pair_damping_spare.push(self.pair_damping[a]);
                        self.pair_dissipated_spare.push(self.pair_dissipated[a]);
                    } else {
                        for (f, d) in self.folded_erg.iter_mut().zip(self.pair_dissipated[a]) {
                            *f += d;
                        }
                    }
                    a += 1;
                }
                std::cmp::Ordering::Greater => {
                    self.pairs_spare.push(Pair::new(new[b]));
                    self.pair_load_spare.push(PairLoad::default());
                    self.pair_damping_spare.push(DVec3::ZERO);
                    self.pair_dissipated_spare.push([0.0; 4]);
                    b += 1;
                }
            }
        }
        std::mem::swap(&mut self.pairs, &mut self.pairs_spare);
        std::mem::swap(&mut self.pair_load, &mut self.pair_load_spare);
        std::mem::swap(&mut self.pair_damping, &mut self.pair_damping_spare);
        std::mem::swap(&mut self.pair_dissipated, &mut self.pair_dissipated_spare);
        // CSR particle -> pairs, entries (pair << 2) | far << 1 | is_j, in pair order (far:
        // below, set for the pairs the pipelined pass's ring does not cover).
        assert!(self.pairs.len() < 1 << 30, "more than 2^30 candidate pairs");
        let n = self.pos.len();
        self.csr_start.clear();
        self.csr_start.resize(n + 1, 0);
        for p in &self.pairs {
            self.csr_start[p.i as usize + 1] += 1;
            self.csr_start[p.j as usize + 1] += 1;
        }
        for k in 0..n {
            self.csr_start[k + 1] += self.csr_start[k];
        }
        self.csr.clear();
        self.csr.resize(2 * self.pairs.len(), 0);
        // Fill with csr_start[k] as the running cursor of particle k (it ends at the start
        // of k + 1), then shift the array back by one.
        for (k, p) in self.pairs.iter().enumerate() {
            let (i, j) = (p.i as usize, p.j as usize);
            self.csr[self.csr_start[i] as usize] = (k as u32) << 2;
            self.csr_start[i] += 1;
            self.csr[self.csr_start[j] as usize] = ((k as u32) << 2) | 1;
            self.csr_start[j] += 1;
        }
        // csr_start[k] now holds the end of k's range = start of k + 1; shift back.
        for k in (1..=n).rev() {
            self.csr_start[k] = self.csr_start[k - 1];
        }
        self.csr_start[0] = 0;
        for s in &mut self.scratch {
            s.disp = DVec3::ZERO;
        }
        self.side_at_rebuild_cm = self.side_cm;
        let (r, far) = if self.pairs.len() >= self.ring_min_pairs {
            ring_layout(&self.pairs, n)
        } else {
            (0, Vec::new())
        };
        self.ring.resize(r, PairLoad::default());
        self.ring.shrink_to_fit();
        if !far.is_empty() {
            let mut is_far = vec![false; self.pairs.len()];
            for &p in &far {
                is_far[p as usize] = true;
            }
            for e in &mut self.csr {
                if is_far[(*e >> 2) as usize] {
                    *e |= 2;
                }
            }
        }
        self.far_pairs = far;
        let chunks = self.pairs.len().max(n).div_ceil(SUM_CHUNK);
        self.chunk_sums.resize(chunks, 0.0);
        // The merge and search buffers are needed only here: release them (rebuilds are rare,
        // one allocation each costs far less than the search) so that the engine holds about
        // half the memory between rebuilds.
        self.pairs_spare = Vec::new();
        self.pair_load_spare = Vec::new();
        self.pair_damping_spare = Vec::new();
        self.pair_dissipated_spare = Vec::new();
        self.pair_keys = Vec::new();
        self.perm = Vec::new();
        self.search = NeighborSearch::default();
        self.rebuilds += 1;
    }

    fn parallel_particles(&self) -> bool {
        self.pos.len() >= PAR_MIN_ITEMS
    }

    fn parallel_pairs(&self) -> bool {
        self.pairs.len() >= PAR_MIN_ITEMS
    }

    /// Sums the pair loads per monomer in CSR order (fixed, thread-independent), without the
    /// event impulses (the initial loads).
    fn accumulate_loads(&mut self) {
        let sums = pair_loads!(self);
        let body = |k: usize, l: &mut Load| {
            // Always with the damping sum (initial loads, rare).
            *l = sums.monomer_sum::<true, false>(k).0;
        };
        if self.pos.len() >= PAR_MIN_ITEMS {
            self.load
                .par_iter_mut()
                .with_min_len(PAR_MIN_LEN)
                .enumerate()
                .for_each(|(k, l)| body(k, l));
        } else {
            self.load
                .iter_mut()
                .enumerate()
                .for_each(|(k, l)| body(k, l));
        }
    }

    fn sum_boundary(&mut self) -> f64 {
        if !self.periodic {
            return 0.0;
        }
        // G = dU/dL at fixed monomer coordinates, in fixed chunks of the pair list. Moving
        // images: only image contacts depend on L, r_ij = x_j + n L - x_i, so
        // G = sum force_i . n. Affine: every separation scales with L, so
        // G = sum force_i . r_ij / L (first order in dL; pair directions do not change).
        let (pairs, loads, pos) = (&self.pairs, &self.pair_load, &self.pos);
        let affine = self.box_motion == BoxMotion::Affine;
        let side = self.side_cm;
        let chunks = pairs.len().div_ceil(SUM_CHUNK);
        if self.chunk_sums.len() < chunks {
            self.chunk_sums.resize(chunks, 0.0);
        }
        let chunk_sum = |(k, s): (usize, &mut f64)| {
            let r = k * SUM_CHUNK..((k + 1) * SUM_CHUNK).min(pairs.len());
            *s = pairs[r.clone()]
                .iter()
                .zip(&loads[r])
                .map(|(p, q)| {
                    if !p.in_contact {
                        0.0
                    } else if affine {
                        let (i, j) = (p.i as usize, p.j as usize);
                        q.force_i.dot(pos[j] + shift_of(p.shift, side) - pos[i]) / side
                    } else if p.shift != [0; 3] {
                        q.force_i.dot(shift_of(p.shift, 1.0))
                    } else {
                        0.0
                    }
                })
                .sum::<f64>();
        };
        let par = self.parallel_pairs();
        let sums = &mut self.chunk_sums[..chunks];
        if par {
            sums.par_iter_mut().enumerate().for_each(chunk_sum);
        } else {
            sums.iter_mut().enumerate().for_each(chunk_sum);
        }
        sums.iter().sum()
    }

    // ------------------------------------------------------------------ stepping

    /// Advances by one time step (velocity Verlet for translation and rotation).
    pub fn step(&mut self) {
        let (p, side_old) = self.kick_params();
        let max_disp2 = self.first_half_pass(&p);
        self.pair_phase(&p, side_old, max_disp2);
        self.second_half_pass(&p);
        self.finish_step();
    }

    /// Advances by `n` steps. The same arithmetic as `n` calls of [`Self::step`] (the results
    /// are bit-identical); without damping (k_n = 0) the second half kick of each step and the
    /// first half kick of the next run as one pass over the monomers (one read of their state
    /// and one parallel region fewer per step).
    pub fn run(&mut self, n: u64) {
        if n == 0 {
            return;
        }
        if self.damping_g_s > 0.0 {
            // The damping work of each kick is summed between the two kicks: separate passes.
            for _ in 0..n {
                self.step();
            }
            return;
        }
        // One thread in open space: the pair pass and the kicks interleaved per block of
        // monomers (same arithmetic, same order; see `pipelined_pair_and_kick_pass`).
        let pipeline = !self.periodic
            && (rayon::current_num_threads() == 1
                || !(self.parallel_pairs() || self.parallel_particles()));
        let (mut p, mut side_old) = self.kick_params();
        let mut max_disp2 = self.first_half_pass(&p);
        // Whether the last pipelined pass found the contacts that break in this step.
        let mut predicted = false;
        for k in 0..n {
            // The pipelined pass runs the pair pass itself (open box: no boundary term).
            if pipeline {
                self.pair_phase_prologue(&p, max_disp2);
                // A pass with the ring needs the last loads of the contacts that break: found
                // by the pass before, or else now (the pass before kept every pair's loads).
                let ring = k + 1 < n && !self.ring.is_empty();
                if ring && !predicted {
                    self.save_breaking_loads();
                }
                predicted = ring;
            } else {
                self.pair_phase(&p, side_old, max_disp2);
            }
            if k + 1 == n {
                // The last step stores its sums for the next call's first half kick.
                if pipeline {
                    self.pipelined_pair_and_kick_pass(&p, None);
                } else {
                    self.second_half_pass(&p);
                }
                self.finish_step();
                break;
            }
            // The next step's box update and kick parameters read only the side and rate,
            // which the pair pass and the second half kick do not touch.
            let (p_next, side_next) = self.kick_params();
            max_disp2 = if pipeline {
                self.pipelined_pair_and_kick_pass(&p, Some(&p_next))
            } else {
                self.fused_kick_pass(&p, &p_next)
            };
            (p, side_old) = (p_next, side_next);
            self.finish_step();
        }
    }

    /// The box update of the coming step and its kick parameters; returns them with the side
    /// before the step. Sets `rate_cm_s` to 0 when the box reaches its minimum side.
    fn kick_params(&mut self) -> (KickDrift, f64) {
        let dt = self.config.dt_s;
        let side_old = self.side_cm;
        let mut side_new = self.side_cm;
        if self.periodic && self.rate_cm_s != 0.0 {
            side_new = self.side_cm + self.rate_cm_s * dt;
            if side_new < self.min_side_cm {
                // The box cannot shrink below two cutoffs (at most one image per pair).
                side_new = self.min_side_cm;
                self.rate_cm_s = 0.0;
            }
        }
        let p = KickDrift {
            dt_s: dt,
            inv_m: 1.0 / self.c.m0_g,
            inv_i: 1.0 / self.c.i0_g_cm2,
            m0_g: self.c.m0_g,
            damping: self.damping_g_s > 0.0,
            periodic: self.periodic,
            side_cm: side_new,
            rate_cm_s: self.image_rate_cm_s(),
            scale: if self.box_motion == BoxMotion::Affine && side_new != side_old {
                side_new / side_old
            } else {
                1.0
            },
        };
        (p, side_old)
    }

    /// First half kick, drift, rotation of this step, wraps; returns the largest squared
    /// displacement since the last rebuild (max is exact in any order). Fixed chunks with
    /// a plain loop inside (less iterator overhead per monomer than a zipped par_iter).
    fn first_half_pass(&mut self, p: &KickDrift) -> f64 {
        let body = |((x, v), ((w, l), (s, a))): FirstHalfChunk| {
            let mut m = 0.0f64;
            for ((x, v), ((w, l), (s, a))) in x.iter_mut().zip(v.iter_mut()).zip(
                w.iter_mut()
                    .zip(l.iter())
                    .zip(s.iter_mut().zip(a.iter_mut())),
            ) {
                p.first_half(x, v, w, l, s, a);
                m = m.max(s.disp.length_squared());
            }
            m
        };
        let (par, n) = (self.parallel_particles(), self.pos.len());
        let data = (
            (&mut self.pos[..], &mut self.vel[..]),
            (
                (&mut self.omega[..], &self.load[..]),
                (&mut self.scratch[..], &mut self.aux[..]),
            ),
        );
        if par {
            par_pieces(data, n, MONOMER_CHUNK, &|_, d| body(d), &f64::max)
        } else {
            body(data)
        }
    }

    /// The middle of a step after the drift: the new side, wraps, the rebuild test, the
    /// pair pass and the boundary term of a moving box.
    fn pair_phase(&mut self, p: &KickDrift, side_old: f64, max_disp2: f64) {
        let dt = self.config.dt_s;
        let side_new = p.side_cm;
        self.pair_phase_prologue(p, max_disp2);
        self.pair_pass(dt);
        if self.periodic && side_new != side_old {
            // d(KE + U)/dt = G dL/dt with G = dU/dL at fixed coordinates (`sum_boundary`),
            // integrated with the trapezoidal rule over the step. (Reads the pair loads and
            // positions only, which the second half kick does not change.)
            let g_new = self.sum_boundary();
            self.boundary_work_erg += 0.5 * (self.boundary_sum + g_new) * (side_new - side_old);
            self.boundary_sum = g_new;
        }
    }

    /// The start of a step's middle: the new side, wraps and the rebuild test.
    fn pair_phase_prologue(&mut self, p: &KickDrift, max_disp2: f64) {
        let side_new = p.side_cm;
        self.side_cm = side_new;
        let any_wrap = self.periodic && self.aux.iter().any(|s| s.wrap != [0; 3]);
        if any_wrap {
            let sc = &self.aux;
            for q in &mut self.pairs {
                let (wi, wj) = (sc[q.i as usize].wrap, sc[q.j as usize].wrap);
                for a in 0..3 {
                    q.shift[a] += wi[a] - wj[a];
                }
            }
            let par = self.parallel_particles();
            self.boundary_work_erg += det_sum(&self.aux, &mut self.chunk_sums, par, |s| s.wrap_ke);
        }
        // Rebuild when a pair may have closed by more than the skin: 2 max|disp| plus the box
        // term. Moving images: an image pair closes by up to sqrt(3)|dL|. Affine: a pair
        // beyond the cutoff c at the rebuild is now at >= S c - 2 max|disp| with
        // S = L / L_rebuild, so the box term is |1 - S| c (about L / c times smaller).
        let box_drift = match self.box_motion {
            BoxMotion::MovingImages => 3f64.sqrt() * (self.side_cm - self.side_at_rebuild_cm).abs(),
            BoxMotion::Affine => {
                (1.0 - self.side_cm / self.side_at_rebuild_cm).abs() * self.cutoff_cm
            }
        };
        if 2.0 * max_disp2.sqrt() + box_drift > self.skin_cm {
            self.rebuild_pair_list();
        }
    }

    /// The pair pass: pointer rotation, twist, plastic corrections, make/break, loads.
    fn pair_pass(&mut self, dt: f64) {
        let ctx = pair_ctx!(self, dt);
        let pass = |chunk: PairChunk| update_pairs(&ctx, &mut PairBlock::new(), chunk);
        let n = self.pairs.len();
        let data = (
            (&mut self.pairs[..], &mut self.pair_load[..]),
            (&mut self.pair_damping[..], &mut self.pair_dissipated[..]),
        );
        if n >= PAR_MIN_ITEMS {
            par_pieces(data, n, PAIR_CHUNK, &|_, d| pass(d), &|(), ()| ());
        } else {
            pass(data);
        }
    }

    /// One thread, open box, no damping: the pair pass and the fused kicks of
    /// [`Self::fused_kick_pass`] interleaved block by block of monomers, so that each block's
    /// monomer state and fresh pair loads are still in cache when its kicks run. After the
    /// pairs with i < b1 (pairs are sorted by i, and i < j) every monomer below b1 has all its
    /// pair loads, and no later pair reads a monomer below b1: kicking [b0, b1) then is the
    /// same arithmetic in the same order as the two separate passes (bit-identical).
    ///
    /// The pair loads are needed only until both monomers are kicked, so they go to a ring
    /// that stays in cache (`ring`, sized at the rebuild) instead of the whole `pair_load`
    /// array, which on large systems streams from memory twice per step (docs/performance.md,
    /// issue 8, seventh round). The one thing a pass reads from the last step's loads is the
    /// break correction of a contact that breaks (it applies the last loads as an impulse), so
    /// the loads of every contact that may break in the coming step are saved
    /// (`saved_next`, `Pair::saved`): a contact at distance d moves apart by at most
    /// |dx_i| + |dx_j| over the coming drift, so with a bound B on |dx| (`dx_bound2`, twice the
    /// largest drift of the step before) the pass marks the contacts beyond
    /// 2 r0 + delta_c - 2 B, and the kicks save every contact of a monomer whose drift exceeds
    /// B after all (both while the ring still holds their loads).
    ///
    /// `next`: the next step's kick parameters, or `None` in the last step of `run`, which
    /// stores the sums for the next call's first half kick instead (the same arithmetic as
    /// [`Self::second_half_pass`]) and writes the whole `pair_load` array (what any next
    /// pass reads). Returns the next step's largest squared displacement (0 without `next`).
    fn pipelined_pair_and_kick_pass(&mut self, p: &KickDrift, next: Option<&KickDrift>) -> f64 {
        debug_assert!(!p.damping && !next.is_some_and(|q| q.damping) && !self.periodic);
        std::mem::swap(&mut self.saved_loads, &mut self.saved_next);
        self.saved_next.clear();
        let n = self.pos.len();
        let dt = self.config.dt_s;
        let ring = next.is_some() && !self.ring.is_empty();
        let mask = if ring {
            self.ring.len() - 1
        } else {
            usize::MAX
        };
        // Marking distance and the drift bound (squared), each with a relative 1e-9 for the
        // rounding of positions and distances (~1e-16 relative).
        let bound2 = self.dx_bound2 * (1.0 + 1e-9);
        let mark_d = if ring {
            (2.0 * self.c.r0_cm + self.c.delta_c_cm) * (1.0 - 1e-9) - 2.0 * bound2.sqrt()
        } else {
            f64::INFINITY
        };
        let mut blk = PairBlock::new();
        let mut c0 = 0usize;
        let mut far = 0usize;
        let mut m = 0.0f64;
        let mut dx_max2 = 0.0f64;
        for b0 in (0..n).step_by(PIPELINE_MONOMERS) {
            let b1 = (b0 + PIPELINE_MONOMERS).min(n);
            let c1 = c0 + self.pairs[c0..].partition_point(|q| (q.i as usize) < b1);
            let ctx = pair_ctx!(self, dt, &self.saved_loads, mark_d);
            let (pairs, damps, diss) = (
                &mut self.pairs[c0..c1],
                &mut self.pair_damping[c0..c1],
                &mut self.pair_dissipated[c0..c1],
            );
            if ring {
                // [c0, c1) is at most one ring long (ring_layout): one wrap at most.
                let s0 = c0 & mask;
                let first = (c1 - c0).min(self.ring.len() - s0);
                let (pa, pb) = pairs.split_at_mut(first);
                let (da, db) = damps.split_at_mut(first);
                let (xa, xb) = diss.split_at_mut(first);
                let (wrapped, tail) = self.ring.split_at_mut(s0);
                update_pairs(&ctx, &mut blk, ((pa, &mut tail[..first]), (da, xa)));
                let rest = pb.len();
                update_pairs(&ctx, &mut blk, ((pb, &mut wrapped[..rest]), (db, xb)));
                // The pairs the ring does not cover are read from the whole array.
                while let Some(&q) = self.far_pairs.get(far).filter(|&&q| (q as usize) < c1) {
                    self.pair_load[q as usize] = self.ring[q as usize & mask];
                    far += 1;
                }
                // The marked contacts' loads, before a later block reuses their entries.
                for (k, q) in (c0..c1).zip(&mut self.pairs[c0..c1]) {
                    if q.saved == MARKED {
                        self.saved_next.push(self.ring[k & mask]);
                        q.saved = self.saved_next.len() as u32;
                    }
                }
            } else {
                let chunk = ((pairs, &mut self.pair_load[c0..c1]), (damps, diss));
                update_pairs(&ctx, &mut blk, chunk);
            }
            let mut sums = pair_loads!(self);
            if ring {
                (sums.load, sums.mask) = (&self.ring, mask);
            }
            self.over_bound.clear();
            for k in b0..b1 {
                let (sum, imp, ang) = if ring {
                    sums.monomer_sum::<false, true>(k)
                } else {
                    sums.monomer_sum::<false, false>(k)
                };
                let (v, w, a) = (&mut self.vel[k], &mut self.omega[k], &mut self.aux[k]);
                p.second_half(v, w, &sum, imp, ang, a);
                if let Some(next) = next {
                    let s = &mut self.scratch[k];
                    next.first_half(&mut self.pos[k], v, w, &sum, s, a);
                    m = m.max(s.disp.length_squared());
                    if ring {
                        let dx2 = (dt * *v).length_squared();
                        dx_max2 = dx_max2.max(dx2);
                        if dx2 > bound2 {
                            self.over_bound.push(k as u32);
                        }
                    }
                } else {
                    self.load[k] = sum;
                }
            }
            // Monomers that drifted more than the bound: all their contacts (the ring still
            // holds the loads of every pair of a monomer of this block).
            for &k in &self.over_bound {
                let k = k as usize;
                for &e in &sums.csr[sums.csr_start[k] as usize..sums.csr_start[k + 1] as usize] {
                    let q = &sums.pairs[(e >> 2) as usize];
                    if q.in_contact && q.saved == 0 {
                        self.saved_next.push(*sums.load_of(e));
                        self.to_flag.push(((e >> 2), self.saved_next.len() as u32));
                    }
                }
            }
            for &(q, idx) in &self.to_flag {
                self.pairs[q as usize].saved = idx;
            }
            self.to_flag.clear();
            c0 = c1;
        }
        // The next step's bound: a multiple (2) of this step's largest drift.
        self.dx_bound2 = self.drift_bound_factor.powi(2) * dx_max2;
        m
    }

    /// Before a pipelined pass with the ring whose pass before did not use it (the first of a
    /// run, or the first after the ring appeared at a rebuild): finds the contacts that break
    /// in the coming pass (the positions are those of its step) and saves their last loads
    /// from `pair_load`, which every pass without the ring writes whole.
    fn save_breaking_loads(&mut self) {
        let two_r0 = 2.0 * self.c.r0_cm;
        // The drift bound of the coming pass: a multiple (2) of the largest drift into this
        // step.
        let dt = self.config.dt_s;
        let v_max2 = self
            .vel
            .iter()
            .map(|v| v.length_squared())
            .fold(0.0, f64::max);
        self.dx_bound2 = self.drift_bound_factor.powi(2) * dt * dt * v_max2;
        self.saved_next.clear();
        for (q, l) in self.pairs.iter_mut().zip(&self.pair_load) {
            q.saved = 0;
            if q.in_contact && breaks_at(&self.c, two_r0, separation(&self.pos, self.side_cm, q)) {
                self.saved_next.push(*l);
                q.saved = self.saved_next.len() as u32;
            }
        }
    }

    /// Per-monomer sums of the pair loads in CSR order, fused with the second half kick; the
    /// damping work of the step.
    fn second_half_pass(&mut self, p: &KickDrift) {
        let sums = pair_loads!(self);
        let body2 = |k0: usize, ((v, w), (l, a)): SecondHalfChunk| {
            for (k, ((v, w), (l, a))) in v
                .iter_mut()
                .zip(w.iter_mut())
                .zip(l.iter_mut().zip(a.iter_mut()))
                .enumerate()
            {
                let k = k0 + k;
                let (sum, imp, ang) = if p.damping {
                    sums.monomer_sum::<true, false>(k)
                } else {
                    sums.monomer_sum::<false, false>(k)
                };
                *l = sum;
                p.second_half(v, w, l, imp, ang, a);
            }
        };
        let (par, n) = (self.parallel_particles(), self.vel.len());
        let data = (
            (&mut self.vel[..], &mut self.omega[..]),
            (&mut self.load[..], &mut self.aux[..]),
        );
        if par {
            par_pieces(data, n, MONOMER_CHUNK, &body2, &|(), ()| ());
        } else {
            body2(0, data);
        }
        if p.damping {
            let par = self.parallel_particles();
            self.damping_erg += det_sum(&self.aux, &mut self.chunk_sums, par, |s| s.damping_work);
        }
    }

    /// Without damping: the second half kick of this step (`p`) and the first half kick of
    /// the next (`next`) per monomer in one pass, the same operations in the same order as
    /// [`Self::second_half_pass`] then [`Self::first_half_pass`]; returns the next step's
    /// largest squared displacement.
    fn fused_kick_pass(&mut self, p: &KickDrift, next: &KickDrift) -> f64 {
        debug_assert!(!p.damping && !next.damping);
        let sums = pair_loads!(self);
        // The per-monomer sums are used by both kicks right away and not stored: the last step
        // of `run` stores them for the next call (`second_half_pass`, or the pipelined pass
        // without a next step).
        let body = |k0: usize, ((x, v), (w, (s, a))): FusedChunk| {
            let mut m = 0.0f64;
            for (k, ((x, v), (w, (s, a)))) in x
                .iter_mut()
                .zip(v.iter_mut())
                .zip(w.iter_mut().zip(s.iter_mut().zip(a.iter_mut())))
                .enumerate()
            {
                let k = k0 + k;
                let (sum, imp, ang) = sums.monomer_sum::<false, false>(k);
                p.second_half(v, w, &sum, imp, ang, a);
                next.first_half(x, v, w, &sum, s, a);
                m = m.max(s.disp.length_squared());
            }
            m
        };
        let (par, n) = (self.parallel_particles(), self.pos.len());
        let data = (
            (&mut self.pos[..], &mut self.vel[..]),
            (
                &mut self.omega[..],
                (&mut self.scratch[..], &mut self.aux[..]),
            ),
        );
        if par {
            par_pieces(data, n, MONOMER_CHUNK, &body, &f64::max)
        } else {
            body(0, data)
        }
    }

    fn finish_step(&mut self) {
        self.time_s += self.config.dt_s;
        self.steps += 1;
    }

    // ------------------------------------------------------------------ access

    /// Monomer positions (cm); periodic positions lie in [0, L).
    pub fn positions(&self) -> &[DVec3] {
        &self.pos
    }

    /// Monomer velocities (cm/s).
    pub fn velocities(&self) -> &[DVec3] {
        &self.vel
    }

    /// Monomer angular velocities (rad/s).
    pub fn angular_velocities(&self) -> &[DVec3] {
        &self.omega
    }

    /// The current contacts with their full history, sorted by (i, j, shift).
    pub fn contacts(&self) -> Vec<ContactRecord> {
        self.pairs
            .iter()
            .filter_map(|p| {
                p.contact().map(|s| ContactRecord {
                    i: p.i as usize,
                    j: p.j as usize,
                    shift: p.shift_i32(),
                    n_i: s.n_i,
                    n_j: s.n_j,
                    twist_rad: s.twist_rad,
                })
            })
            .collect()
    }

    /// The contacting pairs (i, j) without history, appended to `out` after clearing it.
    pub fn contact_pairs(&self, out: &mut Vec<(u32, u32)>) {
        out.clear();
        out.extend(
            self.pairs
                .iter()
                .filter(|p| p.in_contact)
                .map(|p| (p.i, p.j)),
        );
    }

    /// Number of contacts.
    pub fn contact_count(&self) -> usize {
        self.pairs.iter().filter(|p| p.in_contact).count()
    }

    /// Number of monomers.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no monomers.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// The material.
    pub fn material(&self) -> &Material {
        &self.material
    }

    /// The material's derived constants.
    pub fn constants(&self) -> &MaterialConstants {
        &self.c
    }

    /// The configuration (with the current k_n and box side).
    pub fn config(&self) -> EngineConfig {
        let mut c = self.config;
        if self.periodic {
            c.boundary = Boundary::Periodic {
                side_cm: self.side_cm,
            };
        }
        c
    }

    /// Simulated time since construction (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Steps taken since construction.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Pair-list rebuilds so far (including the initial one).
    pub fn pair_list_rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Candidate pairs currently in the pair list (contacts and near neighbours).
    pub fn pair_list_len(&self) -> usize {
        self.pairs.len()
    }

    /// Heap bytes held by the engine's buffers (capacities, not lengths): particle state,
    /// pair list with contact histories, per-pair loads, CSR list and neighbour-search
    /// scratch. The struct itself and the material are not counted (a few hundred bytes).
    pub fn memory_bytes(&self) -> usize {
        fn b<T>(v: &Vec<T>) -> usize {
            v.capacity() * std::mem::size_of::<T>()
        }
        b(&self.pos)
            + b(&self.vel)
            + b(&self.omega)
            + b(&self.load)
            + b(&self.scratch)
            + b(&self.aux)
            + b(&self.pairs)
            + b(&self.pairs_spare)
            + b(&self.pair_keys)
            + b(&self.pair_load)
            + b(&self.pair_load_spare)
            + b(&self.ring)
            + b(&self.saved_loads)
            + b(&self.saved_next)
            + b(&self.over_bound)
            + b(&self.to_flag)
            + b(&self.far_pairs)
            + b(&self.pair_damping)
            + b(&self.pair_damping_spare)
            + b(&self.pair_dissipated)
            + b(&self.pair_dissipated_spare)
            + b(&self.perm)
            + b(&self.csr_start)
            + b(&self.csr)
            + b(&self.chunk_sums)
            + self.search.memory_bytes()
    }

    /// Periodic box side L (cm), `None` for open boundaries.
    pub fn box_side_cm(&self) -> Option<f64> {
        self.periodic.then_some(self.side_cm)
    }

    /// Current box rate dL/dt (cm/s), 0 for open boundaries.
    pub fn box_rate_cm_s(&self) -> f64 {
        self.rate_cm_s
    }

    /// Sets the periodic box side and its rate of change dL/dt; the side then evolves
    /// linearly, L += rate dt per step, until set again. With [`BoxMotion::MovingImages`]
    /// the images move with v_j + n dL/dt (physics.md §3.1 option A); with
    /// [`BoxMotion::Affine`] the coordinates scale with the box (option B, also for a jump).
    /// A jump of the side (side_cm != current side) is allowed; its work is booked to first
    /// order as G (L_new - L_old), G = dU/dL at fixed coordinates. Prefer calling with the
    /// current side and a new rate. The side stops shrinking at 2 (2 r0 + skin).
    pub fn set_box_side(&mut self, side_cm: f64, rate_cm_s: f64) -> Result<(), EngineError> {
        if !self.periodic {
            return Err(EngineError::NotPeriodic);
        }
        if !(side_cm.is_finite() && side_cm >= self.min_side_cm) {
            return Err(EngineError::BoxSide {
                side_cm,
                min_cm: self.min_side_cm,
            });
        }
        if !rate_cm_s.is_finite() {
            return Err(EngineError::BoxRate { rate_cm_s });
        }
        // G = dU/dL at the current loads: tracked by `step` while the side moves (the value
        // of the last step is current), recomputed after steps at a fixed side.
        if self.rate_cm_s == 0.0 {
            self.boundary_sum = self.sum_boundary();
        }
        self.rate_cm_s = rate_cm_s;
        if side_cm == self.side_cm {
            return Ok(());
        }
        self.boundary_work_erg += self.boundary_sum * (side_cm - self.side_cm);
        if self.box_motion == BoxMotion::Affine {
            // Every coordinate scales with the box, nothing wraps.
            let scale = side_cm / self.side_cm;
            let top = side_cm * (1.0 - f64::EPSILON);
            for x in &mut self.pos {
                *x = (*x * scale).clamp(DVec3::ZERO, DVec3::splat(top));
            }
        } else {
            // Keep positions in [0, L): wrap (velocity shifted to the image's, KE change booked
            // as boundary work) and re-express the pair shifts.
            for (x, (v, s)) in self
                .pos
                .iter_mut()
                .zip(self.vel.iter_mut().zip(self.aux.iter_mut()))
            {
                s.wrap = [0; 3];
                let before = *v;
                for a in 0..3 {
                    let f = (x[a] / side_cm).floor();
                    if f != 0.0 {
                        x[a] = (x[a] - f * side_cm).clamp(0.0, side_cm * (1.0 - f64::EPSILON));
                        v[a] -= f * rate_cm_s;
                        s.wrap[a] = -(f as i8);
                    }
                }
                self.boundary_work_erg +=
                    0.5 * self.c.m0_g * (v.length_squared() - before.length_squared());
            }
            let sc = &self.aux;
            for q in &mut self.pairs {
                let (wi, wj) = (sc[q.i as usize].wrap, sc[q.j as usize].wrap);
                for a in 0..3 {
                    q.shift[a] += wi[a] - wj[a];
                }
            }
        }
        self.side_cm = side_cm;
        self.rebuild_pair_list();
        self.evaluate_initial_loads();
        Ok(())
    }

    /// How a changing box moves the monomers ([`BoxMotion`]); moving images by default.
    pub fn box_motion(&self) -> BoxMotion {
        self.box_motion
    }

    /// Selects how a changing box moves the monomers (physics.md §3.1 options A and B).
    /// Periodic engines only.
    pub fn set_box_motion(&mut self, motion: BoxMotion) -> Result<(), EngineError> {
        if !self.periodic {
            return Err(EngineError::NotPeriodic);
        }
        self.box_motion = motion;
        // dU/dL differs between the two motions.
        self.boundary_sum = self.sum_boundary();
        Ok(())
    }

    /// Velocity of the image cell (1, 0, 0) relative to the home cell: dL/dt with moving
    /// images, 0 in the affine (peculiar-velocity) frame.
    fn image_rate_cm_s(&self) -> f64 {
        match self.box_motion {
            BoxMotion::MovingImages => self.rate_cm_s,
            BoxMotion::Affine => 0.0,
        }
    }

    /// Sets the damping coefficient k_n (>= 0, finite).
    pub fn set_k_n(&mut self, k_n: f64) -> Result<(), EngineError> {
        check_k_n(k_n)?;
        self.config.k_n = k_n;
        self.damping_g_s = pair::damping_coefficient_g_s(&self.c, k_n);
        if self.damping_g_s == 0.0 {
            // Without damping the pair pass leaves the damping forces alone: clear them.
            self.pair_damping.fill(DVec3::ZERO);
        }
        Ok(())
    }

    /// The energy ledger now (serial sum in a fixed order). Costs about as much as a step
    /// (one JKR solve per contact): call it every ~100 steps rather than every step.
    pub fn ledger(&self) -> EnergyLedger {
        let c = &self.c;
        let mut l = EnergyLedger::default();
        for v in &self.vel {
            l.kinetic_translation_erg += 0.5 * c.m0_g * v.length_squared();
        }
        for w in &self.omega {
            l.kinetic_rotation_erg += 0.5 * c.i0_g_cm2 * w.length_squared();
        }
        let mut d = self.folded_erg;
        for (p, pd) in self.pairs.iter().zip(&self.pair_dissipated) {
            for (a, b) in d.iter_mut().zip(pd) {
                *a += b;
            }
            if let Some(st) = p.contact() {
                let r = self.separation(p.i as usize, p.j as usize, p.shift_i32());
                let dist = r.length();
                let x = pair::normal_force(c, 2.0 * c.r0_cm - dist).a_over_a0;
                l.stored_normal_erg += pair::normal_energy_erg(c, x);
                let s = st.spring_energies(c, r / dist);
                l.stored_sliding_erg += s.sliding_erg;
                l.stored_rolling_erg += s.rolling_erg;
                l.stored_twisting_erg += s.twisting_erg;
            }
        }
        l.dissipated_rolling_erg = d[D_ROLL];
        l.dissipated_sliding_erg = d[D_SLIDE];
        l.dissipated_twisting_erg = d[D_TWIST];
        l.dissipated_breaking_erg = d[D_BREAK];
        l.dissipated_damping_erg = self.damping_erg;
        l.boundary_work_erg = self.boundary_work_erg;
        l
    }

    /// Virial pressure P = [sum m0 |v|^2 + sum_contacts r_ij . F_ij] / (3 V) (dyn cm^-2),
    /// with r_ij = x_i - (x_j + n L) and F_ij the total contact force on i (JKR + sliding +
    /// damping) (physics.md §3.2, option A: streaming velocity 0). `None` in open space.
    pub fn virial_pressure_dyn_cm2(&self) -> Option<f64> {
        if !self.periodic {
            return None;
        }
        let mut kin = 0.0;
        for v in &self.vel {
            kin += self.c.m0_g * v.length_squared();
        }
        let mut vir = 0.0;
        for ((p, q), fd) in self
            .pairs
            .iter()
            .zip(&self.pair_load)
            .zip(&self.pair_damping)
        {
            if p.in_contact {
                let r_ij = -self.separation(p.i as usize, p.j as usize, p.shift_i32());
                vir += r_ij.dot(q.force_i + *fd);
            }
        }
        Some((kin + vir) / (3.0 * self.side_cm.powi(3)))
    }
}

fn check_k_n(k_n: f64) -> Result<(), EngineError> {
    if !(k_n.is_finite() && k_n >= 0.0) {
        return Err(EngineError::DampingCoefficient { k_n });
    }
    Ok(())
}

#[inline(always)]
fn shift_of(s: [i8; 3], side_cm: f64) -> DVec3 {
    DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64) * side_cm
}

/// Data of a parallel loop that can be cut at an item index: slices and tuples of slices of
/// the same length.
trait Split: Sized + Send {
    fn split_at(self, mid: usize) -> (Self, Self);
}

impl<T: Send> Split for &mut [T] {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        self.split_at_mut(mid)
    }
}

impl<T: Sync> Split for &[T] {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        <[T]>::split_at(self, mid)
    }
}

impl<A: Split, B: Split> Split for (A, B) {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a0, a1) = self.0.split_at(mid);
        let (b0, b1) = self.1.split_at(mid);
        ((a0, b0), (a1, b1))
    }
}

/// How long the first half of a split waits for its stolen second half by spinning before
/// it blocks in rayon (a stalled or descheduled thief on a busy machine).
const SPIN_LIMIT: std::time::Duration = std::time::Duration::from_micros(500);

/// Waits until `done` spinning (with `help`, running pending rayon jobs meanwhile: the
/// stolen pieces of a halving) and yielding to the OS now and then, for at most
/// [`SPIN_LIMIT`]; then returns, and the caller's join blocks as usual.
fn wait_awake(done: &AtomicBool, help: bool) {
    let t0 = std::time::Instant::now();
    let mut idle = 0u32;
    while !done.load(Ordering::Acquire) {
        if help {
            if let Some(rayon::Yield::Executed) = rayon::yield_now() {
                continue;
            }
        }
        idle += 1;
        if idle % 64 == 0 {
            if t0.elapsed() > SPIN_LIMIT {
                break;
            }
            std::thread::yield_now();
        } else {
            std::hint::spin_loop();
        }
    }
}

/// Parallel loop over `data` (`len` items) in contiguous pieces: `leaf(offset, piece)` runs
/// on each piece (`offset` = index of its first item) and the results are combined with
/// `reduce` (which must not depend on how the items were cut: e.g. `max`, or `()`). On two
/// threads the pass is self-scheduled from both ends ([`two_ended`]); on other thread counts
/// it is rayon's adaptive halving into multiples of `chunk` items ([`pieces_rec`]).
fn par_pieces<S, R>(
    data: S,
    len: usize,
    chunk: usize,
    leaf: &(impl Fn(usize, S) -> R + Sync),
    reduce: &(impl Fn(R, R) -> R + Sync),
) -> R
where
    S: Split,
    R: Send,
{
    let threads = rayon::current_num_threads();
    if threads == 2 {
        return two_ended(data, len, chunk, leaf, reduce);
    }
    pieces_rec(
        data,
        0,
        len.div_ceil(chunk),
        chunk,
        threads,
        false,
        threads,
        leaf,
        reduce,
    )
}

/// What is left of a two-ended pass: its first item's index, its length and its data.
struct Ends<S> {
    rest: std::sync::Mutex<Option<(usize, usize, S)>>,
    /// Pieces are multiples of this many items.
    quantum: usize,
}

impl<S: Split> Ends<S> {
    /// The size of the next piece when `left` items are left: an eighth of them (guided
    /// self-scheduling), between 1 and 16 quanta.
    #[inline]
    fn piece_len(&self, left: usize) -> usize {
        (left / 8 / self.quantum).clamp(1, 16) * self.quantum
    }

    /// The next piece from the front (`back` false) or the back, with its offset; `None`
    /// when the pass is done.
    #[inline]
    fn take(&self, back: bool) -> Option<(usize, S)> {
        let mut rest = self.rest.lock().unwrap_or_else(|e| e.into_inner());
        let (off, len, data) = rest.take()?;
        let k = self.piece_len(len);
        if len <= k {
            return Some((off, data));
        }
        if back {
            let (a, b) = data.split_at(len - k);
            *rest = Some((off, len - k, a));
            Some((off + len - k, b))
        } else {
            let (a, b) = data.split_at(k);
            *rest = Some((off + k, len - k, b));
            Some((off, a))
        }
    }
}

/// [`par_pieces`] on two threads: the calling thread takes pieces from the front of the
/// pass and the other from the back until they meet. Each thread keeps one contiguous range,
/// so pass after pass the same monomers and pairs stay in its core's cache, as with halves
/// (self-scheduling from one end, pieces alternating between the threads, ran at 1.6-1.9e7
/// monomer-steps/s on the 16k benchmark where the halving ran at ~2.3e7);
/// the meeting point follows the threads' speed, and the pieces shrink as the pass runs out
/// (an eighth of what is left, a quarter to four times `chunk`), so a pass costs a few
/// dozen uncontended locks and ends with at most a small piece of waiting. Against the
/// halving cut into one-chunk pieces (the engine before this scheme) the median 10-step call
/// was ~3 % shorter on the development VM (in-process random alternation;
/// docs/performance.md, issue 8 fifth round).
fn two_ended<S, R>(
    data: S,
    len: usize,
    chunk: usize,
    leaf: &(impl Fn(usize, S) -> R + Sync),
    reduce: &(impl Fn(R, R) -> R + Sync),
) -> R
where
    S: Split,
    R: Send,
{
    if len == 0 {
        return leaf(0, data);
    }
    let ends = Ends {
        rest: std::sync::Mutex::new(Some((0, len, data))),
        quantum: (chunk / 4).max(1),
    };
    let work = |back: bool| {
        let mut acc: Option<R> = None;
        while let Some((off, piece)) = ends.take(back) {
            let r = leaf(off, piece);
            acc = Some(match acc {
                None => r,
                Some(a) => reduce(a, r),
            });
        }
        acc
    };
    let started = AtomicBool::new(false);
    let done = AtomicBool::new(false);
    let (a, b) = rayon::join(
        || {
            let r = work(false);
            // The other thread is on its last piece: wait for it awake, not asleep inside
            // join (no pieces of this pass are pending). Not started: join runs it here and
            // it finds nothing left.
            if started.load(Ordering::Acquire) {
                wait_awake(&done, false);
            }
            r
        },
        || {
            started.store(true, Ordering::Release);
            let r = work(true);
            done.store(true, Ordering::Release);
            r
        },
    );
    match (a, b) {
        (Some(a), Some(b)) => reduce(a, b),
        (Some(r), None) | (None, Some(r)) => r,
        (None, None) => unreachable!("a pass of {len} > 0 items has a first piece"),
    }
}

/// Rayon's adaptive halving over fixed chunks (about one piece per thread, split further
/// where work is stolen); the thread that finished its half waits for a stolen other half
/// by spinning (running other pending pieces through `rayon::yield_now`) instead of going to
/// sleep: waking a sleeping thread costs 40-100 us on the development VM, at every end of a
/// parallel pass.
#[allow(clippy::too_many_arguments)]
fn pieces_rec<S, R>(
    data: S,
    offset: usize,
    chunks: usize,
    chunk: usize,
    mut splits: usize,
    migrated: bool,
    threads: usize,
    leaf: &(impl Fn(usize, S) -> R + Sync),
    reduce: &(impl Fn(R, R) -> R + Sync),
) -> R
where
    S: Split,
    R: Send,
{
    let split = chunks > 1
        && if migrated {
            splits = threads.max(splits / 2);
            true
        } else if splits > 0 {
            splits /= 2;
            true
        } else {
            false
        };
    if !split {
        return leaf(offset, data);
    }
    let mid = chunks / 2;
    let (a, b) = data.split_at(mid * chunk);
    let started = AtomicBool::new(false);
    let done = AtomicBool::new(false);
    let (ra, rb) = rayon::join_context(
        |ctx| {
            let r = pieces_rec(
                a,
                offset,
                mid,
                chunk,
                splits,
                ctx.migrated(),
                threads,
                leaf,
                reduce,
            );
            // The other half was stolen and runs: wait for it awake (helping with pending
            // pieces) rather than asleep inside join. Not started: join runs it here.
            if started.load(Ordering::Acquire) {
                wait_awake(&done, true);
            }
            r
        },
        |ctx| {
            started.store(true, Ordering::Release);
            let r = pieces_rec(
                b,
                offset + mid * chunk,
                chunks - mid,
                chunk,
                splits,
                ctx.migrated(),
                threads,
                leaf,
                reduce,
            );
            done.store(true, Ordering::Release);
            r
        },
    );
    reduce(ra, rb)
}

/// Deterministic sum: fixed chunks summed in order, whatever the thread count.
fn det_sum<T: Sync>(
    items: &[T],
    sums: &mut Vec<f64>,
    parallel: bool,
    f: impl Fn(&T) -> f64 + Sync,
) -> f64 {
    let chunks = items.len().div_ceil(SUM_CHUNK);
    if sums.len() < chunks {
        sums.resize(chunks, 0.0);
    }
    let sums = &mut sums[..chunks];
    let chunk_sum = |(s, c): (&mut f64, &[T])| *s = c.iter().map(&f).sum::<f64>();
    if parallel {
        sums.par_iter_mut()
            .zip(items.par_chunks(SUM_CHUNK))
            .for_each(chunk_sum);
    } else {
        sums.iter_mut()
            .zip(items.chunks(SUM_CHUNK))
            .for_each(chunk_sum);
    }
    sums.iter().sum()
}

/// Unit quaternion of the rotation by the vector `phi` (angle |phi| about phi/|phi|).
/// Per-step angles are tiny (|omega| dt ~ 1e-4), so sin and cos of the half angle come from
/// their Taylor series, exact to rounding below |phi|/2 = 1e-3 (first omitted terms
/// ~h^8/9! < 1e-29); larger angles use sin/cos.
#[inline(always)]
fn rotation_quat(phi: DVec3) -> DQuat {
    let h2 = 0.25 * phi.length_squared();
    if h2 < 1e-6 {
        // Reciprocal constants: the terms they scale are below 1e-6 of the result.
        let sin_over_h =
            1.0 - h2 * (1.0 / 6.0) * (1.0 - h2 * (1.0 / 20.0) * (1.0 - h2 * (1.0 / 42.0)));
        let cos_h = 1.0 - h2 * 0.5 * (1.0 - h2 * (1.0 / 12.0) * (1.0 - h2 * (1.0 / 30.0)));
        let v = (0.5 * sin_over_h) * phi;
        DQuat::from_xyzw(v.x, v.y, v.z, cos_h)
    } else {
        DQuat::from_scaled_axis(phi)
    }
}

/// The zipped per-monomer chunks of the first half kick.
type FirstHalfChunk<'a> = (
    (&'a mut [DVec3], &'a mut [DVec3]),
    (
        (&'a mut [DVec3], &'a [Load]),
        (&'a mut [Scratch], &'a mut [StepAux]),
    ),
);

/// The zipped per-monomer slices of the second half kick fused with the next step's first
/// half kick.
type FusedChunk<'a> = (
    (&'a mut [DVec3], &'a mut [DVec3]),
    (&'a mut [DVec3], (&'a mut [Scratch], &'a mut [StepAux])),
);

/// The zipped per-pair chunks of the pair pass (state, loads, damping forces, dissipation).
type PairChunk<'a> = (
    (&'a mut [Pair], &'a mut [PairLoad]),
    (&'a mut [DVec3], &'a mut [[f64; 4]]),
);

/// The zipped per-monomer chunks (with their chunk index) of the fused accumulation and
/// second half kick.
type SecondHalfChunk<'a> = (
    (&'a mut [DVec3], &'a mut [DVec3]),
    (&'a mut [Load], &'a mut [StepAux]),
);

impl PairLoads<'_> {
    /// The loads of the pair of CSR entry `e`.
    #[inline(always)]
    fn load_of(&self, e: u32) -> &PairLoad {
        let pair = (e >> 2) as usize;
        if e & 2 == 0 {
            &self.load[pair & self.mask]
        } else {
            &self.far[pair]
        }
    }

    /// Sum of monomer `k`'s pair loads over its CSR entries, in order, and the event
    /// impulses (linear, angular) of this step.
    #[inline(always)]
    fn monomer_sum<const DAMPING: bool, const RING: bool>(&self, k: usize) -> (Load, DVec3, DVec3) {
        let entries = &self.csr[self.csr_start[k] as usize..self.csr_start[k + 1] as usize];
        let (pd, pairs) = (self.damping, self.pairs);
        let mut acc = Load::default();
        let mut imp = DVec3::ZERO;
        let mut ang = DVec3::ZERO;
        for &e in entries {
            let pair = (e >> 2) as usize;
            // Without the ring every load is in the whole array (`load` = `far`).
            let q = if RING {
                self.load_of(e)
            } else {
                &self.load[pair]
            };
            // Without damping every damping force is zero: not read.
            let fd = if DAMPING { pd[pair] } else { DVec3::ZERO };
            let is_i = e & 1 == 0;
            if q.event_k == 0.0 || pairs[pair].in_contact {
                // The side as a sign and an index, not a branch: a monomer's entries mix both
                // sides, so the branch mispredicts. (a - b and a + (-1) b are the same double.)
                let sign = 1.0 - 2.0 * f64::from(e & 1);
                acc.force += sign * q.force_i;
                if DAMPING {
                    acc.damping += sign * fd;
                }
                acc.torque += [q.torque_i, q.torque_j][(e & 1) as usize];
                if q.event_k != 0.0 {
                    // Made this step: extra impulse k (F + F_d).
                    let j = q.event_k * (q.force_i + fd);
                    if is_i {
                        imp += j;
                    } else {
                        imp -= j;
                    }
                }
            } else {
                // Broken this step: only the impulses of the last loads.
                let j = q.event_k * (q.force_i + fd);
                if is_i {
                    imp += j;
                    ang += q.event_k * q.torque_i;
                } else {
                    imp -= j;
                    ang += q.event_k * q.torque_j;
                }
            }
        }
        (acc, imp, ang)
    }
}

/// Parameters of the per-monomer half kicks.
struct KickDrift {
    dt_s: f64,
    inv_m: f64,
    inv_i: f64,
    m0_g: f64,
    damping: bool,
    periodic: bool,
    side_cm: f64,
    rate_cm_s: f64,
    /// Affine rescaling of this step, L(t+dt) / L(t) (1 with moving images).
    scale: f64,
}

impl KickDrift {
    /// v(t+dt/2), omega(t+dt/2), x(t+dt), the rotation over the step, and the wrap.
    #[inline(always)]
    fn first_half(
        &self,
        x: &mut DVec3,
        v: &mut DVec3,
        w: &mut DVec3,
        l: &Load,
        s: &mut Scratch,
        a: &mut StepAux,
    ) {
        let h = 0.5 * self.dt_s;
        let v0 = *v;
        *v += (h * self.inv_m) * (l.force + l.damping);
        // Exact work of the damping force in this kick: F_d . (v0 + v1)/2 * dt/2.
        if self.damping {
            a.damping_work = -0.5 * h * l.damping.dot(v0 + *v);
        } else if self.periodic {
            a.damping_work = 0.0;
        }
        *w += (h * self.inv_i) * l.torque;
        let dx = self.dt_s * *v;
        *x += dx;
        // The affine part is left out of `disp`: it changes a pair separation by at most
        // |1 - scale| |r_ij| < |dL|, which the rebuild test already covers with sqrt(3) |dL|.
        if self.scale != 1.0 {
            *x *= self.scale;
        }
        s.disp += dx;
        s.rot = rotation_quat(self.dt_s * *w);
        if self.damping || self.periodic {
            a.wrap = [0; 3];
            a.wrap_ke = 0.0;
        }
        if self.periodic {
            let aux = a;
            let l_new = self.side_cm;
            let before = *v;
            for a in 0..3 {
                // Leaving through a face: replaced by its image, which sits at x -+ L and
                // moves with v -+ dL/dt (physics.md §3.1 option A).
                if x[a] >= l_new {
                    x[a] -= l_new;
                    v[a] -= self.rate_cm_s;
                    aux.wrap[a] = -1;
                } else if x[a] < 0.0 {
                    x[a] += l_new;
                    if x[a] >= l_new {
                        x[a] = 0.0;
                    }
                    v[a] += self.rate_cm_s;
                    aux.wrap[a] = 1;
                }
            }
            if aux.wrap != [0; 3] {
                aux.wrap_ke = 0.5 * self.m0_g * (v.length_squared() - before.length_squared());
            }
        }
    }

    /// v(t+dt), omega(t+dt), with the event impulses `imp` and `ang` of this step.
    #[inline(always)]
    fn second_half(
        &self,
        v: &mut DVec3,
        w: &mut DVec3,
        l: &Load,
        imp: DVec3,
        ang: DVec3,
        a: &mut StepAux,
    ) {
        let h = 0.5 * self.dt_s;
        let v0 = *v;
        *v += (h * self.inv_m) * (l.force + l.damping);
        if self.damping {
            a.damping_work -= 0.5 * h * l.damping.dot(v0 + *v);
        }
        *w += (h * self.inv_i) * l.torque;
        if imp != DVec3::ZERO || ang != DVec3::ZERO {
            *v += self.inv_m * imp;
            *w += self.inv_i * ang;
        }
    }
}

/// [`update_pair_block`] over consecutive blocks of the pairs of `chunk`, in pair order.
#[inline(always)]
fn update_pairs(ctx: &PairCtx, blk: &mut PairBlock, ((qs, outs), (damps, diss)): PairChunk) {
    for ((q, out), (damp, diss)) in qs
        .chunks_mut(PAIR_BLOCK)
        .zip(outs.chunks_mut(PAIR_BLOCK))
        .zip(
            damps
                .chunks_mut(PAIR_BLOCK)
                .zip(diss.chunks_mut(PAIR_BLOCK)),
        )
    {
        update_pair_block(ctx, blk, q, out, damp, diss);
    }
}

/// Working arrays of [`update_pair_block`], one set per chunk of the pair pass and reused by
/// its blocks (initialising them for every block cost ~35 instructions per monomer-step).
struct PairBlock {
    r: [DVec3; PAIR_BLOCK],
    d2: [f64; PAIR_BLOCK],
    rot: [(DQuat, DQuat); PAIR_BLOCK],
    pointers: [(DVec3, DVec3); PAIR_BLOCK],
    dw: [DVec3; PAIR_BLOCK],
    d: [f64; PAIR_BLOCK],
    inv_d: [f64; PAIR_BLOCK],
    live: [bool; PAIR_BLOCK],
    e: [DVec3; PAIR_BLOCK],
    dn: [f64; PAIR_BLOCK],
    parts: [pair::SpringParts; PAIR_BLOCK],
    y: [f64; PAIR_BLOCK],
}

impl PairBlock {
    /// Finite start values (d = 1, delta/delta_0 = 1) for the whole-block loops' unused lanes.
    fn new() -> Self {
        Self {
            r: [DVec3::ZERO; PAIR_BLOCK],
            d2: [1.0; PAIR_BLOCK],
            rot: [(DQuat::IDENTITY, DQuat::IDENTITY); PAIR_BLOCK],
            pointers: [(DVec3::X, DVec3::X); PAIR_BLOCK],
            dw: [DVec3::ZERO; PAIR_BLOCK],
            d: [1.0; PAIR_BLOCK],
            inv_d: [1.0; PAIR_BLOCK],
            live: [false; PAIR_BLOCK],
            e: [DVec3::ZERO; PAIR_BLOCK],
            dn: [1.0; PAIR_BLOCK],
            parts: [pair::SpringParts::default(); PAIR_BLOCK],
            y: [1.0; PAIR_BLOCK],
        }
    }
}

/// Pairs in one step, a block of at most [`PAIR_BLOCK`]: make/break, pointer rotation, twist,
/// plastic corrections, loads.
///
/// The work runs in stages over the block (reads of both monomers, pointers and separations;
/// distances; JKR inversion; pointer rotations; make/break; twist and plastic corrections;
/// loads) instead of pair by pair: each pair's arithmetic is unchanged (the results are
/// bit-identical to a pair-by-pair update), but the long dependency chains of one pair
/// (square root and division of the distance, the two quaternion rotations, the a(delta)
/// polynomial and Newton divisions) and the cache misses of the far monomer are independent
/// across the block, so they overlap in the out-of-order core, and the branch-free stages
/// vectorise (docs/performance.md, issue 8 third round).
///
/// Make/break timing correction. The JKR force jumps at creation (0 -> -8/9 F_c) and at
/// breaking (-5/9 F_c -> 0). Velocity Verlet applies a force for half a step on either side
/// of the step in which the event is detected, whereas the event happened at some time inside
/// the step; the mismatch is an O(F_c v dt) energy error per event with a random sign (it
/// depends on the phase of the event within the step) that spoils the sticking threshold.
/// The exact crossing time follows from the (mid-step) normal velocity: the contact existed
/// for tau = delta/u of the step at creation and for tau = dt + (delta + delta_c)/u_sep at
/// breaking, so an extra impulse F (tau - dt/2) is added in the second half kick.
#[inline(always)]
fn update_pair_block(
    ctx: &PairCtx,
    blk: &mut PairBlock,
    qs: &mut [Pair],
    outs: &mut [PairLoad],
    damps: &mut [DVec3],
    diss: &mut [[f64; 4]],
) {
    const B: usize = PAIR_BLOCK;
    let n = qs.len();
    debug_assert!(n <= B && outs.len() == n && damps.len() == n && diss.len() == n);
    let c = ctx.c;
    let two_r0 = 2.0 * c.r0_cm;
    let PairBlock {
        r,
        d2,
        rot,
        pointers,
        dw,
        d,
        inv_d,
        live,
        e,
        dn,
        parts,
        y,
    } = blk;
    // All per-monomer reads of the block first: their cache misses (j is anywhere) overlap.
    for k in 0..n {
        let (i, j) = (qs[k].i as usize, qs[k].j as usize);
        r[k] = separation_of(ctx, &qs[k]);
        d2[k] = r[k].length_squared();
        rot[k] = (ctx.scratch[i].rot, ctx.scratch[j].rot);
        dw[k] = ctx.omega[i] - ctx.omega[j];
        // The state of a pair without contact holds unit pointers too (fresh or last).
        pointers[k] = (qs[k].state.n_i, qs[k].state.n_j);
    }
    // Whole-block loops (they vectorise); lanes past n hold earlier finite values, unused.
    for k in 0..B {
        d[k] = d2[k].sqrt();
        inv_d[k] = 1.0 / d[k];
        dn[k] = (two_r0 - d[k]) / c.delta_0_cm;
    }
    // JKR inversion (the fast path, branch-free) for the whole block, early: its long
    // dependency chains (polynomial, two Newton divisions) overlap the make/break tests and
    // the pointer rotations, which do not depend on it. Lanes that are not live contacts
    // compute a value nobody reads.
    for k in 0..B {
        y[k] = pair::contact_radius_sqrt_fast(dn[k]);
    }
    // Pointers are fixed in the bodies: rotate with each monomer's rotation over the step
    // (the whole block, before make/break so that these chains overlap the tests too; only
    // live contacts store the result; unused lanes hold unit vectors).
    for k in 0..B {
        pointers[k] = (
            rotate_pointer(rot[k].0, pointers[k].0),
            rotate_pointer(rot[k].1, pointers[k].1),
        );
    }
    // Make/break, and the contacts that go on.
    for k in 0..n {
        live[k] = false;
        let q = &mut qs[k];
        let saved = std::mem::take(&mut q.saved);
        if !q.in_contact {
            // Contact creation at delta >= 0 (physics.md §1.2).
            if d2[k] > two_r0 * two_r0 {
                outs[k] = PairLoad::default();
                if ctx.damping_g_s > 0.0 {
                    damps[k] = DVec3::ZERO;
                }
            } else {
                make_contact(ctx, q, r[k], d2[k], &mut outs[k], &mut damps[k]);
            }
            continue;
        }
        let ek = r[k] * inv_d[k];
        if breaks_at_distance(c, two_r0, d[k]) {
            // The pipelined pass keeps the last loads of breaking contacts apart.
            if let Some(last) = (saved as usize)
                .checked_sub(1)
                .and_then(|s| ctx.saved.get(s))
            {
                outs[k] = *last;
            }
            break_contact(ctx, q, ek, d[k], &mut outs[k], &mut damps[k], &mut diss[k]);
            continue;
        }
        e[k] = ek;
        live[k] = true;
    }
    for k in 0..n {
        if !live[k] {
            continue;
        }
        let Some(st) = qs[k].contact_mut() else {
            continue;
        };
        let ek = e[k];
        (st.n_i, st.n_j) = pointers[k];
        // d(phi_t)/dt = (omega_i - omega_j) . e, with the mid-step angular velocities.
        st.twist_rad += ctx.dt_s * dw[k].dot(ek);
        let (p, dd) = st.correct(c, ek);
        if let Some(dd) = dd {
            diss[k][D_ROLL] += dd.rolling_erg;
            diss[k][D_SLIDE] += dd.sliding_erg;
            diss[k][D_TWIST] += dd.twisting_erg;
        }
        parts[k] = p;
    }
    for k in 0..n {
        if !live[k] {
            continue;
        }
        let yk = if pair::in_fast_range(dn[k]) {
            y[k]
        } else {
            pair::contact_radius_sqrt(dn[k])
        };
        let f_n = pair::force_from_sqrt_ratio_dyn(c, yk);
        let Some(st) = qs[k].contact() else {
            continue;
        };
        outs[k] = contact_loads(c, st, e[k], inv_d[k], f_n, &parts[k]);
        if ctx.damping_g_s > 0.0 {
            damps[k] = damping_force(ctx, qs[k].i as usize, qs[k].j as usize, qs[k].shift, e[k]);
        }
    }
    if ctx.mark_d < f64::INFINITY {
        // Contacts (made or kept) that may break in the next step.
        for k in 0..n {
            if qs[k].in_contact && d[k] > ctx.mark_d {
                qs[k].saved = MARKED;
            }
        }
    }
}

/// Creation of the contact of pair `q` at separation `r` (|r|^2 = d2 <= (2 r0)^2), with the
/// creation-time correction (see `update_pair_block`).
#[cold]
#[inline(never)]
fn make_contact(
    ctx: &PairCtx,
    q: &mut Pair,
    r: DVec3,
    d2: f64,
    out: &mut PairLoad,
    damp: &mut DVec3,
) {
    let c = ctx.c;
    let (i, j) = (q.i as usize, q.j as usize);
    let d = d2.sqrt();
    let inv_d = 1.0 / d;
    let e = r * inv_d;
    let st = ContactState::fresh(e);
    q.set_contact(Some(st));
    let mut load = evaluate(c, &st, e, d, inv_d, &st.spring_parts(c, e));
    *damp = damping_force(ctx, i, j, q.shift, e);
    // Approach speed over the step (the drift used the mid-step velocities).
    let u = (ctx.vel[i] - ctx.vel[j] - shift_of(q.shift, ctx.rate_cm_s)).dot(e);
    let delta = 2.0 * c.r0_cm - d;
    if u > 0.0 {
        let dt = ctx.dt_s;
        let tau = (delta / u).min(dt);
        load.event_k = tau - 0.5 * dt;
    }
    *out = load;
}

/// Breaking of the contact of pair `q` (distance `d` along `e`), with the break-time
/// correction from the last loads `*out` (see `update_pair_block`).
#[cold]
#[inline(never)]
fn break_contact(
    ctx: &PairCtx,
    q: &mut Pair,
    e: DVec3,
    d: f64,
    out: &mut PairLoad,
    damp: &mut DVec3,
    dissipated_erg: &mut [f64; 4],
) {
    let c = ctx.c;
    let (i, j) = (q.i as usize, q.j as usize);
    let Some(&st) = q.contact() else { return };
    // Breaking: the remaining stored energy is dissipated (physics.md §1.6).
    let springs = st.spring_energies(c, e).total_erg();
    dissipated_erg[D_BREAK] += pair::normal_energy_erg(c, crate::jkr::X_BREAK) + springs;
    q.set_contact(None);
    let delta = 2.0 * c.r0_cm - d;
    let dt = ctx.dt_s;
    let u_sep = (ctx.vel[j] + shift_of(q.shift, ctx.rate_cm_s) - ctx.vel[i]).dot(e);
    if u_sep > 0.0 {
        let tau = (dt + (delta + c.delta_c_cm) / u_sep).clamp(0.0, dt);
        let k = tau - 0.5 * dt;
        if k != 0.0 {
            // Carries the last loads (and damping force) for the impulses only.
            out.event_k = k;
            return;
        }
    }
    *out = PairLoad::default();
    *damp = DVec3::ZERO;
}

/// x_j + shift L - x_i (no shift arithmetic for the common unshifted pair).
#[inline(always)]
fn separation_of(ctx: &PairCtx, q: &Pair) -> DVec3 {
    separation(ctx.pos, ctx.side_cm, q)
}

/// x_j + shift L - x_i of pair `q` with positions `pos` and box side `side_cm`.
#[inline(always)]
fn separation(pos: &[DVec3], side_cm: f64, q: &Pair) -> DVec3 {
    let (i, j) = (q.i as usize, q.j as usize);
    if q.shift == [0; 3] {
        pos[j] - pos[i]
    } else {
        pos[j] + shift_of(q.shift, side_cm) - pos[i]
    }
}

/// The break test of a contact at centre distance `d_cm` (`two_r0` = 2 r0): delta < -delta_c
/// (physics.md §1.2). One function for the pair pass and for [`Engine::save_breaking_loads`],
/// which must find exactly the contacts the coming pass breaks.
#[inline(always)]
fn breaks_at_distance(c: &MaterialConstants, two_r0: f64, d_cm: f64) -> bool {
    two_r0 - d_cm < -c.delta_c_cm
}

/// [`breaks_at_distance`] at separation `r`, its distance computed as the pair pass does.
#[inline(always)]
fn breaks_at(c: &MaterialConstants, two_r0: f64, r: DVec3) -> bool {
    breaks_at_distance(c, two_r0, r.length_squared().sqrt())
}

/// The pipelined pass's load ring: its length R (a power of two; 0 for none) and the "far"
/// pairs, which it does not cover, in pair order. Pair p is written with the pairs of the
/// block of its monomer i and read by the kicks of that block and of the block of j
/// (`PIPELINE_MONOMERS` monomers each); p + R is written with its own i's block, so the ring
/// covers p if R >= span(p) = (first pair of the block after j's) - p. The monomer numbering
/// keeps contact partners close (aggregate-gen numbers them in reverse Cuthill-McKee order),
/// but a candidate pair of the pair list need not be a contact, and a few are far apart in
/// index: R is the smallest power of two that covers all but 1/64 of the pairs (and at least
/// one block's pairs), the others keep their loads in `pair_load` as well. No ring when R
/// would be more than half the pair list.
fn ring_layout(pairs: &[Pair], n: usize) -> (usize, Vec<u32>) {
    let blocks = n.div_ceil(PIPELINE_MONOMERS);
    // Block starts in pair index (pairs are sorted by i).
    let mut start = vec![pairs.len(); blocks + 1];
    for (k, q) in pairs.iter().enumerate().rev() {
        start[q.i as usize / PIPELINE_MONOMERS] = k;
    }
    for b in (0..blocks).rev() {
        start[b] = start[b].min(start[b + 1]);
    }
    let span = |k: usize, q: &Pair| start[q.j as usize / PIPELINE_MONOMERS + 1] - k;
    // Spans by power of two: count[b] = pairs with span in (2^(b-1), 2^b].
    let mut count = [0usize; 65];
    for (k, q) in pairs.iter().enumerate() {
        count[span(k, q).next_power_of_two().trailing_zeros() as usize] += 1;
    }
    let block_max = start.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0);
    let mut r = block_max.next_power_of_two();
    let mut uncovered: usize = count[r.trailing_zeros() as usize + 1..].iter().sum();
    while uncovered * 64 > pairs.len() {
        r *= 2;
        uncovered -= count[r.trailing_zeros() as usize];
    }
    if 2 * r > pairs.len() {
        return (0, Vec::new());
    }
    let far = pairs
        .iter()
        .enumerate()
        .filter(|&(k, q)| span(k, q) > r)
        .map(|(k, _)| k as u32)
        .collect();
    (r, far)
}

/// A unit pointer rotated by the unit quaternion `q` (v + 2w (b x v) + 2 b x (b x v)) and
/// renormalised to first order, n (3 - |n|^2)/2: an error |n|^2 - 1 = d becomes O(d^2), as
/// exact as a square root for the d ~ eps of a rotation. Branch-free, so the block's rotation
/// loop vectorises (6 % of the step against a fallback to `normalize` beyond |d| = 1e-8,
/// which never ran: every pointer is unit to rounding, because fresh pointers are unit
/// vectors, plastic corrections normalise, and `normalised_records` normalises records off by
/// more than 1e-8).
#[inline(always)]
fn rotate_pointer(q: DQuat, v: DVec3) -> DVec3 {
    let b = DVec3::new(q.x, q.y, q.z);
    let t = 2.0 * b.cross(v);
    let w = v + q.w * t + b.cross(t);
    w * (1.5 - 0.5 * w.length_squared())
}

/// Damping force on i of a contact along `e` (zero for k_n = 0):
/// F_i = -k_n (m0/t_c) [(v_i - v_j').e] e with the image velocity v_j' = v_j + n dL/dt
/// (physics.md §2, §3.1).
#[inline(always)]
fn damping_force(ctx: &PairCtx, i: usize, j: usize, shift: [i8; 3], e: DVec3) -> DVec3 {
    if ctx.damping_g_s > 0.0 {
        let v_rel = ctx.vel[j] + shift_of(shift, ctx.rate_cm_s) - ctx.vel[i];
        (ctx.damping_g_s * v_rel.dot(e)) * e
    } else {
        DVec3::ZERO
    }
}

/// Loads of a contact (pure function of the state), from its distance `d`, `inv_d = 1/d`,
/// the unit vector `e` and the spring parts of its state.
#[inline(always)]
fn evaluate(
    c: &MaterialConstants,
    st: &ContactState,
    e: DVec3,
    d: f64,
    inv_d: f64,
    parts: &pair::SpringParts,
) -> PairLoad {
    let nf = pair::normal_force(c, 2.0 * c.r0_cm - d);
    contact_loads(c, st, e, inv_d, nf.force_dyn, parts)
}

/// [`evaluate`] with the JKR normal force `f_n_dyn` (> 0 repulsive) already known.
#[inline(always)]
fn contact_loads(
    c: &MaterialConstants,
    st: &ContactState,
    e: DVec3,
    inv_d: f64,
    f_n_dyn: f64,
    parts: &pair::SpringParts,
) -> PairLoad {
    let t = st.loads_from_parts(c, e, inv_d, parts);
    // F_n > 0 is repulsive: pushes i away from j, along -e.
    let force_i = t.force_i_dyn - f_n_dyn * e;
    PairLoad {
        force_i,
        torque_i: t.torque_i_dyn_cm,
        torque_j: t.torque_j_dyn_cm,
        event_k: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// Everything a run leaves behind, for bit-wise comparisons.
    type Snapshot = (
        Vec<DVec3>,
        Vec<DVec3>,
        Vec<DVec3>,
        Vec<ContactRecord>,
        EnergyLedger,
        Option<f64>,
        u64,
    );

    fn snapshot(e: &Engine) -> Snapshot {
        (
            e.positions().to_vec(),
            e.velocities().to_vec(),
            e.angular_velocities().to_vec(),
            e.contacts(),
            e.ledger(),
            e.virial_pressure_dyn_cm2(),
            e.pair_list_rebuilds(),
        )
    }

    /// `make` builds the engine; it is advanced by `steps` with `run` in pieces and with
    /// single `step` calls, on 1 and 2 threads: all four must agree bit for bit.
    fn run_matches_steps(make: &(dyn Fn() -> Engine + Sync), steps: u64) -> Snapshot {
        let go = |threads: usize, by_step: bool| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut e = make();
                if by_step {
                    for _ in 0..steps {
                        e.step();
                    }
                } else {
                    // Uneven pieces (a single step too) so that the pass boundaries move.
                    let mut left = steps;
                    for piece in [1, 7, 64].iter().cycle() {
                        let k = (*piece).min(left);
                        e.run(k);
                        left -= k;
                        if left == 0 {
                            break;
                        }
                    }
                }
                snapshot(&e)
            })
        };
        let a = go(1, true);
        for (threads, by_step) in [(1, false), (2, false), (2, true)] {
            let b = go(threads, by_step);
            assert!(a.0 == b.0 && a.1 == b.1 && a.2 == b.2, "state differs");
            assert!(a.3 == b.3, "contacts differ");
            assert_eq!(a.4, b.4);
            assert_eq!(a.5, b.5);
            assert_eq!(a.6, b.6);
        }
        a
    }

    /// Without damping `run` fuses each second half kick with the next first half kick:
    /// bit-identical to single steps, in open space (3000 monomers: parallel paths).
    #[test]
    fn fused_run_matches_single_steps_open() {
        let m = Material::ice();
        let c = m.constants().unwrap();
        let make = || {
            let (pos, vel) = crate::synthetic::random_aggregate(&m, 3000, 5, 0.3, 300.0).unwrap();
            let n = pos.len();
            let w = vec![DVec3::new(1.0, -2.0, 0.5) * (300.0 / c.r0_cm); n];
            let cfg = EngineConfig::with_default_dt(&c, 0.0, Boundary::Open);
            Engine::from_parts(&m, pos, vel, w, vec![], cfg).unwrap()
        };
        let a = run_matches_steps(&make, 300);
        assert!(a.6 > 1, "no rebuild during the run");
    }

    /// The pipelined pass's load ring: on 9000 monomers (five blocks) the ring covers all but
    /// the far pairs (the random walk's branches join monomers far apart in index), contacts
    /// break and form under 600 cm/s rms, and `run` (the ring, the far pairs' copies, the
    /// breaking contacts' saved loads, the whole array in the last step of each call) stays
    /// bit-identical to single steps and to two threads (the whole array throughout).
    #[test]
    fn pipelined_ring_matches_single_steps() {
        let m = Material::ice();
        let c = m.constants().unwrap();
        // Drift bounds: the default, zero (the kicks save every contact), huge (the pass
        // marks every contact).
        for factor in [2.0, 0.0, 1e12] {
            let make = || {
                let (pos, vel) =
                    crate::synthetic::random_aggregate(&m, 9000, 8, 0.01, 600.0).unwrap();
                let n = pos.len();
                let w = vec![DVec3::new(-0.5, 1.0, 2.0) * (300.0 / c.r0_cm); n];
                let cfg = EngineConfig::with_default_dt(&c, 0.0, Boundary::Open);
                let mut e = Engine::from_parts(&m, pos, vel, w, vec![], cfg).unwrap();
                // The ring from the first rebuild on (the pair list is the same either way).
                e.ring_min_pairs = 0;
                e.drift_bound_factor = factor;
                e.rebuild_pair_list();
                e
            };
            let e = make();
            assert!(!e.ring.is_empty() && e.ring.len() < e.pairs.len() / 2);
            assert!(!e.far_pairs.is_empty());
            let a = run_matches_steps(&make, 200);
            assert!(a.4.dissipated_breaking_erg > 0.0, "no contact broke");
        }
    }

    /// The same in a shrinking periodic box (wraps, image contacts, boundary work), for both
    /// box motions.
    #[test]
    fn fused_run_matches_single_steps_periodic() {
        let m = Material::silicate();
        let c = m.constants().unwrap();
        for motion in [BoxMotion::MovingImages, BoxMotion::Affine] {
            let make = || {
                let k = 14;
                let a = 2.05 * c.r0_cm;
                let mut rng = rand_pcg::Pcg64::seed_from_u64(4);
                let mut u = || rng.random_range(-1.0..1.0);
                let (mut pos, mut vel) = (Vec::new(), Vec::new());
                for i in 0..k {
                    for j in 0..k {
                        for l in 0..k {
                            let jit = DVec3::new(u(), u(), u()) * 0.02 * c.r0_cm;
                            pos.push((DVec3::new(i as f64, j as f64, l as f64) + 0.5) * a + jit);
                            vel.push(DVec3::new(u(), u(), u()) * 300.0);
                        }
                    }
                }
                let side = k as f64 * a;
                let n = pos.len();
                let cfg =
                    EngineConfig::with_default_dt(&c, 0.0, Boundary::Periodic { side_cm: side });
                let mut e =
                    Engine::from_parts(&m, pos, vel, vec![DVec3::ZERO; n], vec![], cfg).unwrap();
                e.set_box_motion(motion).unwrap();
                e.set_box_side(side, -2000.0).unwrap();
                e
            };
            let a = run_matches_steps(&make, 300);
            assert!(a.3.iter().any(|r| r.shift != [0; 3]), "no image contact");
            assert!(a.4.boundary_work_erg != 0.0);
        }
    }

    /// `par_pieces` hands every item to exactly one leaf, with its offset, on 1, 2 and 3
    /// threads (the two-ended scheme and the halving), for lengths around the piece sizes.
    #[test]
    fn par_pieces_covers_each_item_once() {
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            for chunk in [1, 4, 256] {
                for len in [0, 1, 3, 63, 64, 65, 1000, 4097, 25_000] {
                    let mut v = vec![u32::MAX; len];
                    let count = pool.install(|| {
                        par_pieces(
                            &mut v[..],
                            len,
                            chunk,
                            &|off, piece: &mut [u32]| {
                                for (i, x) in piece.iter_mut().enumerate() {
                                    assert_eq!(*x, u32::MAX, "item {} twice", off + i);
                                    *x = (off + i) as u32;
                                }
                                piece.len()
                            },
                            &|a, b| a + b,
                        )
                    });
                    assert_eq!(count, len, "threads {threads} chunk {chunk} len {len}");
                    assert!(v.iter().enumerate().all(|(i, &x)| x == i as u32));
                }
            }
        }
    }

    /// The series quaternion agrees with glam's sin/cos construction to rounding.
    #[test]
    fn rotation_quat_matches_axis_angle() {
        for &t in &[0.0, 1e-12, 1e-6, 1e-4, 1.9e-3, 2.1e-3, 0.3] {
            let phi = DVec3::new(0.3, -0.8, 0.52).normalize() * t;
            let a = rotation_quat(phi);
            let b = DQuat::from_scaled_axis(phi);
            assert!((a - b).length() < 4e-16, "t = {t}: {a} vs {b}");
            assert!((a.length() - 1.0).abs() < 4e-16);
        }
    }
}
