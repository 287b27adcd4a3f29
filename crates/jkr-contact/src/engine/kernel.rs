//! The pair kernel: one step of a block of pairs (pointer rotation, twist, plastic
//! corrections, make/break with its timing correction, loads), and the contact loads and
//! damping force it evaluates (docs/physics.md §1-§2).

use glam::{DQuat, DVec3};

use super::integrator::rotate_pointer;
use super::pair_list::{Pair, PairLoad, MARKED};
use super::particles::Scratch;
use super::periodic::{separation, shift_of};
use crate::pair::{self, ContactState};
use crate::MaterialConstants;

/// Pairs per block of the staged pair update (`update_pair_block`); divides `PAIR_CHUNK`.
const PAIR_BLOCK: usize = 8;
/// Channels of the per-pair dissipation accumulators.
pub(crate) const D_ROLL: usize = 0;
pub(crate) const D_SLIDE: usize = 1;
pub(crate) const D_TWIST: usize = 2;
pub(crate) const D_BREAK: usize = 3;

/// Read-only data of the pair pass.
pub(crate) struct PairCtx<'a> {
    pub(crate) c: &'a MaterialConstants,
    pub(crate) pos: &'a [DVec3],
    pub(crate) vel: &'a [DVec3],
    pub(crate) omega: &'a [DVec3],
    pub(crate) scratch: &'a [Scratch],
    pub(crate) side_cm: f64,
    pub(crate) rate_cm_s: f64,
    pub(crate) dt_s: f64,
    pub(crate) damping_g_s: f64,
    /// Last loads of the contacts that break in this step, indexed by `Pair::saved`, in
    /// the pipelined pass (whose ring does not keep the last step's loads); empty in the
    /// other passes, which keep every pair's loads from one step to the next.
    pub(crate) saved: &'a [PairLoad],
    /// Contacts farther apart than this (cm) after the pass may break in the next step: the
    /// pass marks them (`MARKED`) for the pipelined pass to save their loads; infinite in
    /// the other passes.
    pub(crate) mark_d: f64,
}

/// The [`PairCtx`] of engine `$e` for a step of `$dt` seconds. A macro rather than a method:
/// it borrows only the fields it names, so the pair arrays can be borrowed mutably beside it.
macro_rules! pair_ctx {
    ($e:expr, $dt:expr) => {
        pair_ctx!($e, $dt, &[], f64::INFINITY)
    };
    ($e:expr, $dt:expr, $saved:expr, $mark_d:expr) => {
        $crate::engine::kernel::PairCtx {
            c: &$e.c,
            pos: &$e.particles.pos,
            vel: &$e.particles.vel,
            omega: &$e.particles.omega,
            scratch: &$e.particles.scratch,
            side_cm: $e.pbox.side_cm,
            rate_cm_s: $e.pbox.image_rate_cm_s(),
            dt_s: $dt,
            damping_g_s: $e.damping_g_s,
            saved: $saved,
            mark_d: $mark_d,
        }
    };
}
pub(crate) use pair_ctx;

/// The zipped per-pair chunks of the pair pass (state, loads, damping forces, dissipation).
pub(crate) type PairChunk<'a> = (
    (&'a mut [Pair], &'a mut [PairLoad]),
    (&'a mut [DVec3], &'a mut [[f64; 4]]),
);

/// [`update_pair_block`] over consecutive blocks of the pairs of `chunk`, in pair order.
#[inline(always)]
pub(crate) fn update_pairs(
    ctx: &PairCtx,
    blk: &mut PairBlock,
    ((qs, outs), (damps, diss)): PairChunk,
) {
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
pub(crate) struct PairBlock {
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
    pub(crate) fn new() -> Self {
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
/// vectorise (docs/performance.md).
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
        r[k] = separation(ctx.pos, ctx.side_cm, i, j, qs[k].shift);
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
            // Contact creation at delta >= 0 (docs/physics.md §1.2).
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
    // Breaking: the remaining stored energy is dissipated (docs/physics.md §1.6).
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

/// The break test of a contact at centre distance `d_cm` (`two_r0` = 2 r0): delta < -delta_c
/// (docs/physics.md §1.2). One function for the pair pass and for
/// [`super::Engine::save_breaking_loads`], which must find exactly the contacts the coming
/// pass breaks.
#[inline(always)]
fn breaks_at_distance(c: &MaterialConstants, two_r0: f64, d_cm: f64) -> bool {
    two_r0 - d_cm < -c.delta_c_cm
}

/// [`breaks_at_distance`] at separation `r`, its distance computed as the pair pass does.
#[inline(always)]
pub(crate) fn breaks_at(c: &MaterialConstants, two_r0: f64, r: DVec3) -> bool {
    breaks_at_distance(c, two_r0, r.length_squared().sqrt())
}

/// Damping force on i of a contact along `e` (zero for k_n = 0):
/// F_i = -k_n (m0/t_c) [(v_i - v_j').e] e with the image velocity v_j' = v_j + n dL/dt
/// (docs/physics.md §2, §3.1).
#[inline(always)]
pub(crate) fn damping_force(ctx: &PairCtx, i: usize, j: usize, shift: [i8; 3], e: DVec3) -> DVec3 {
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
pub(crate) fn evaluate(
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
