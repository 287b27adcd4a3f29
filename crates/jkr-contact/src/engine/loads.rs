//! The per-monomer sums of the pair loads in CSR order (fixed whatever the thread count),
//! with the make/break impulses of the step.

use glam::DVec3;
use rayon::prelude::*;

use super::pair_list::{Pair, PairLoad};
use super::parallel::{PAR_MIN_ITEMS, PAR_MIN_LEN};
use super::particles::Load;
use super::Engine;

/// The pair loads as the per-monomer sums read them: each monomer's CSR entries
/// `(pair << 2) | far << 1 | is_j` (in pair order, fixed whatever the thread count), the
/// loads (pair p at `load[p & mask]`: the whole array with `mask` = `usize::MAX`, or the
/// pipelined pass's ring; a far pair at `far[p]`), the damping forces and the pairs' contact
/// flags.
pub(crate) struct PairLoads<'a> {
    pub(crate) csr_start: &'a [u32],
    pub(crate) csr: &'a [u32],
    pub(crate) mask: usize,
    pub(crate) load: &'a [PairLoad],
    /// Where the pairs with the far bit in their CSR entry keep their loads: `PairList::load`.
    pub(crate) far: &'a [PairLoad],
    pub(crate) damping: &'a [DVec3],
    pub(crate) pairs: &'a [Pair],
}

/// The [`PairLoads`] of engine `$e` (a macro for the same reason as
/// [`super::kernel::pair_ctx!`]).
macro_rules! pair_loads {
    ($e:expr) => {
        $crate::engine::loads::PairLoads {
            csr_start: &$e.list.csr_start,
            csr: &$e.list.csr,
            mask: usize::MAX,
            load: &$e.list.load,
            far: &$e.list.load,
            damping: &$e.list.damping,
            pairs: &$e.list.pairs,
        }
    };
}
pub(crate) use pair_loads;

impl Engine {
    /// Sums the pair loads per monomer in CSR order (fixed, thread-independent), without the
    /// event impulses (the initial loads).
    pub(crate) fn accumulate_loads(&mut self) {
        let sums = pair_loads!(self);
        let body = |k: usize, l: &mut Load| {
            // Always with the damping sum (initial loads, rare).
            *l = sums.monomer_sum::<true, false>(k).0;
        };
        if self.particles.pos.len() >= PAR_MIN_ITEMS {
            self.particles
                .load
                .par_iter_mut()
                .with_min_len(PAR_MIN_LEN)
                .enumerate()
                .for_each(|(k, l)| body(k, l));
        } else {
            self.particles
                .load
                .iter_mut()
                .enumerate()
                .for_each(|(k, l)| body(k, l));
        }
    }
}

impl PairLoads<'_> {
    /// The loads of the pair of CSR entry `e`.
    #[inline(always)]
    pub(crate) fn load_of(&self, e: u32) -> &PairLoad {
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
    pub(crate) fn monomer_sum<const DAMPING: bool, const RING: bool>(
        &self,
        k: usize,
    ) -> (Load, DVec3, DVec3) {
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
