//! The one-thread pipelined pass (pair pass and kicks interleaved per block of monomers),
//! writing its pair loads into the ring of `ring.rs` and saving the loads of breaking
//! contacts. An optimisation only: the same arithmetic in the same order as the separate
//! passes.

use super::integrator::KickDrift;
use super::kernel::{breaks_at, pair_ctx, update_pairs, PairBlock};
use super::loads::pair_loads;
use super::pair_list::{PairLoad, MARKED};
use super::periodic::separation;
use super::ring::{ring_layout, PIPELINE_MONOMERS};
use super::Engine;

impl Engine {
    /// One thread, open box, no damping: the pair pass and the fused kicks of
    /// [`Self::fused_kick_pass`] interleaved block by block of monomers, so that each block's
    /// monomer state and fresh pair loads are still in cache when its kicks run. After the
    /// pairs with i < b1 (pairs are sorted by i, and i < j) every monomer below b1 has all its
    /// pair loads, and no later pair reads a monomer below b1: kicking [b0, b1) then is the
    /// same arithmetic in the same order as the two separate passes (bit-identical).
    ///
    /// The pair loads are needed only until both monomers are kicked, so they go to a ring
    /// that stays in cache (`ring`, sized at the rebuild) instead of the whole
    /// `PairList::load` array, which on large systems streams from memory twice per step
    /// (docs/performance.md). The one thing a pass reads from the last step's loads is the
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
    /// [`Self::second_half_pass`]) and writes the whole `PairList::load` array (what any next
    /// pass reads). Returns the next step's largest squared displacement (0 without `next`).
    pub(crate) fn pipelined_pair_and_kick_pass(
        &mut self,
        p: &KickDrift,
        next: Option<&KickDrift>,
    ) -> f64 {
        debug_assert!(!p.damping && !next.is_some_and(|q| q.damping) && !self.pbox.periodic);
        std::mem::swap(&mut self.pipe.saved_loads, &mut self.pipe.saved_next);
        self.pipe.saved_next.clear();
        let n = self.particles.pos.len();
        let dt = self.config.dt_s;
        let ring = next.is_some() && !self.pipe.ring.is_empty();
        self.count.ring_passes += u64::from(ring);
        let mask = if ring {
            self.pipe.ring.len() - 1
        } else {
            usize::MAX
        };
        // Marking distance and the drift bound (squared), each with a relative 1e-9 for the
        // rounding of positions and distances (~1e-16 relative).
        let bound2 = self.pipe.dx_bound2 * (1.0 + 1e-9);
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
            let c1 = c0 + self.list.pairs[c0..].partition_point(|q| (q.i as usize) < b1);
            let ctx = pair_ctx!(self, dt, &self.pipe.saved_loads, mark_d);
            let (pairs, damps, diss) = (
                &mut self.list.pairs[c0..c1],
                &mut self.list.damping[c0..c1],
                &mut self.list.dissipated[c0..c1],
            );
            if ring {
                // [c0, c1) is at most one ring long (ring_layout): one wrap at most.
                let s0 = c0 & mask;
                let first = (c1 - c0).min(self.pipe.ring.len() - s0);
                let (pa, pb) = pairs.split_at_mut(first);
                let (da, db) = damps.split_at_mut(first);
                let (xa, xb) = diss.split_at_mut(first);
                let (wrapped, tail) = self.pipe.ring.split_at_mut(s0);
                update_pairs(&ctx, &mut blk, ((pa, &mut tail[..first]), (da, xa)));
                let rest = pb.len();
                update_pairs(&ctx, &mut blk, ((pb, &mut wrapped[..rest]), (db, xb)));
                // The pairs the ring does not cover are read from the whole array.
                while let Some(&q) = self.pipe.far_pairs.get(far).filter(|&&q| (q as usize) < c1) {
                    self.list.load[q as usize] = self.pipe.ring[q as usize & mask];
                    far += 1;
                }
                // The marked contacts' loads, before a later block reuses their entries.
                for (k, q) in (c0..c1).zip(&mut self.list.pairs[c0..c1]) {
                    if q.saved == MARKED {
                        self.pipe.saved_next.push(self.pipe.ring[k & mask]);
                        q.saved = self.pipe.saved_next.len() as u32;
                    }
                }
            } else {
                let chunk = ((pairs, &mut self.list.load[c0..c1]), (damps, diss));
                update_pairs(&ctx, &mut blk, chunk);
            }
            let mut sums = pair_loads!(self);
            if ring {
                (sums.load, sums.mask) = (&self.pipe.ring, mask);
            }
            self.pipe.over_bound.clear();
            for k in b0..b1 {
                let (sum, imp, ang) = if ring {
                    sums.monomer_sum::<false, true>(k)
                } else {
                    sums.monomer_sum::<false, false>(k)
                };
                let (v, w, a) = (
                    &mut self.particles.vel[k],
                    &mut self.particles.omega[k],
                    &mut self.particles.aux[k],
                );
                p.second_half(v, w, &sum, imp, ang, a);
                if let Some(next) = next {
                    let s = &mut self.particles.scratch[k];
                    next.first_half(&mut self.particles.pos[k], v, w, &sum, s, a);
                    m = m.max(s.disp.length_squared());
                    if ring {
                        let dx2 = (dt * *v).length_squared();
                        dx_max2 = dx_max2.max(dx2);
                        if dx2 > bound2 {
                            self.pipe.over_bound.push(k as u32);
                        }
                    }
                } else {
                    self.particles.load[k] = sum;
                }
            }
            // Monomers that drifted more than the bound: all their contacts (the ring still
            // holds the loads of every pair of a monomer of this block).
            for &k in &self.pipe.over_bound {
                let k = k as usize;
                for &e in &sums.csr[sums.csr_start[k] as usize..sums.csr_start[k + 1] as usize] {
                    let q = &sums.pairs[(e >> 2) as usize];
                    if q.in_contact && q.saved == 0 {
                        self.pipe.saved_next.push(*sums.load_of(e));
                        self.pipe
                            .to_flag
                            .push(((e >> 2), self.pipe.saved_next.len() as u32));
                    }
                }
            }
            for &(q, idx) in &self.pipe.to_flag {
                self.list.pairs[q as usize].saved = idx;
            }
            self.pipe.to_flag.clear();
            c0 = c1;
        }
        // The next step's bound: a multiple (2) of this step's largest drift.
        self.pipe.dx_bound2 = self.pipe.drift_bound_factor.powi(2) * dx_max2;
        m
    }

    /// Before a pipelined pass with the ring whose pass before did not use it (the first of a
    /// run, or the first after the ring appeared at a rebuild): finds the contacts that break
    /// in the coming pass (the positions are those of its step) and saves their last loads
    /// from `PairList::load`, which every pass without the ring writes whole.
    pub(crate) fn save_breaking_loads(&mut self) {
        let two_r0 = 2.0 * self.c.r0_cm;
        // The drift bound of the coming pass: a multiple (2) of the largest drift into this
        // step.
        let dt = self.config.dt_s;
        let v_max2 = self
            .particles
            .vel
            .iter()
            .map(|v| v.length_squared())
            .fold(0.0, f64::max);
        self.pipe.dx_bound2 = self.pipe.drift_bound_factor.powi(2) * dt * dt * v_max2;
        self.pipe.saved_next.clear();
        for (q, l) in self.list.pairs.iter_mut().zip(&self.list.load) {
            q.saved = 0;
            if q.in_contact
                && breaks_at(
                    &self.c,
                    two_r0,
                    separation(
                        &self.particles.pos,
                        self.pbox.side_cm,
                        q.i as usize,
                        q.j as usize,
                        q.shift,
                    ),
                )
            {
                self.pipe.saved_next.push(*l);
                q.saved = self.pipe.saved_next.len() as u32;
            }
        }
    }
}

impl Engine {
    /// Sizes the load ring for the new pair list and marks the far pairs' CSR entries (part of
    /// each pair-list rebuild; no ring below `ring_min_pairs` pairs).
    pub(crate) fn layout_ring(&mut self) {
        let n = self.particles.pos.len();
        let (r, far) = if self.list.pairs.len() >= self.pipe.ring_min_pairs {
            ring_layout(&self.list.pairs, n)
        } else {
            (0, Vec::new())
        };
        self.pipe.ring.resize(r, PairLoad::default());
        self.pipe.ring.shrink_to_fit();
        if !far.is_empty() {
            let mut is_far = vec![false; self.list.pairs.len()];
            for &p in &far {
                is_far[p as usize] = true;
            }
            for e in &mut self.list.csr {
                if is_far[(*e >> 2) as usize] {
                    *e |= 2;
                }
            }
        }
        self.pipe.far_pairs = far;
    }
}
