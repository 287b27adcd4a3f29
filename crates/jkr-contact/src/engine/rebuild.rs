//! The pair-list rebuild: a merge of the old list with the neighbour search's candidates
//! (`neighbors.rs`), keeping every pair's state, and the particle -> pair CSR index.

use super::pair_list::{Pair, PairLoad, RebuildBuffers};
use super::parallel::SUM_CHUNK;
use super::Engine;
use glam::DVec3;

impl Engine {
    /// Rebuilds the candidate pair list (pairs closer than 2 r0 + skin), keeping the state of
    /// existing pairs and every active contact, and the particle -> pair CSR list.
    pub(crate) fn rebuild_pair_list(&mut self) {
        let side = self.pbox.periodic.then_some(self.pbox.side_cm);
        let parallel = self.list.spare.search.find_pairs(
            &self.particles.pos,
            side,
            self.list.cutoff_cm,
            &mut self.list.spare.keys,
        );
        self.count.parallel_searches += u64::from(parallel);
        // Old pairs must be sorted for the merge, together with their last loads (the
        // break-timing correction of the coming pair pass reads them). Wraps can change
        // shifts and hence the order: co-sort through a reused permutation buffer.
        if !self.list.pairs.windows(2).all(|w| w[0].key() < w[1].key()) {
            self.list.spare.perm.clear();
            self.list.spare.perm.extend(0..self.list.pairs.len() as u32);
            let pairs = &self.list.pairs;
            self.list
                .spare
                .perm
                .sort_unstable_by_key(|&k| pairs[k as usize].key());
            self.list.spare.pairs.clear();
            self.list.spare.load.clear();
            self.list.spare.damping.clear();
            self.list.spare.dissipated.clear();
            for &k in &self.list.spare.perm {
                self.list.spare.pairs.push(self.list.pairs[k as usize]);
                self.list.spare.load.push(self.list.load[k as usize]);
                self.list.spare.damping.push(self.list.damping[k as usize]);
                self.list
                    .spare
                    .dissipated
                    .push(self.list.dissipated[k as usize]);
            }
            std::mem::swap(&mut self.list.pairs, &mut self.list.spare.pairs);
            std::mem::swap(&mut self.list.load, &mut self.list.spare.load);
            std::mem::swap(&mut self.list.damping, &mut self.list.spare.damping);
            std::mem::swap(&mut self.list.dissipated, &mut self.list.spare.dissipated);
        }
        self.list.spare.pairs.clear();
        self.list.spare.load.clear();
        // Exact capacity for the usual case (every old pair still a candidate).
        self.list
            .spare
            .pairs
            .reserve_exact(self.list.spare.keys.len());
        self.list
            .spare
            .load
            .reserve_exact(self.list.spare.keys.len());
        self.list.spare.damping.clear();
        self.list
            .spare
            .damping
            .reserve_exact(self.list.spare.keys.len());
        self.list.spare.dissipated.clear();
        self.list
            .spare
            .dissipated
            .reserve_exact(self.list.spare.keys.len());
        let (mut a, mut b) = (0usize, 0usize);
        let (old, new) = (&self.list.pairs, &self.list.spare.keys);
        while a < old.len() || b < new.len() {
            let take_old = match (old.get(a), new.get(b)) {
                (Some(o), Some(k)) => o.key().cmp(k),
                (Some(_), None) => std::cmp::Ordering::Less,
                (None, Some(_)) => std::cmp::Ordering::Greater,
                (None, None) => unreachable!(),
            };
            match take_old {
                std::cmp::Ordering::Equal => {
                    self.list.spare.pairs.push(old[a]);
                    self.list.spare.load.push(self.list.load[a]);
                    self.list.spare.damping.push(self.list.damping[a]);
                    self.list.spare.dissipated.push(self.list.dissipated[a]);
                    a += 1;
                    b += 1;
                }
                std::cmp::Ordering::Less => {
                    // A pair that left the cutoff: keep it if still in contact (cannot happen
                    // while skin > delta_c, kept for robustness), else fold its tallies.
                    let o = old[a];
                    if o.in_contact {
                        self.list.spare.pairs.push(o);
                        self.list.spare.load.push(self.list.load[a]);
                        self.list.spare.damping.push(self.list.damping[a]);
                        self.list.spare.dissipated.push(self.list.dissipated[a]);
                    } else {
                        for (f, d) in self
                            .tally
                            .folded_erg
                            .iter_mut()
                            .zip(self.list.dissipated[a])
                        {
                            *f += d;
                        }
                    }
                    a += 1;
                }
                std::cmp::Ordering::Greater => {
                    self.list.spare.pairs.push(Pair::new(new[b]));
                    self.list.spare.load.push(PairLoad::default());
                    self.list.spare.damping.push(DVec3::ZERO);
                    self.list.spare.dissipated.push([0.0; 4]);
                    b += 1;
                }
            }
        }
        std::mem::swap(&mut self.list.pairs, &mut self.list.spare.pairs);
        std::mem::swap(&mut self.list.load, &mut self.list.spare.load);
        std::mem::swap(&mut self.list.damping, &mut self.list.spare.damping);
        std::mem::swap(&mut self.list.dissipated, &mut self.list.spare.dissipated);
        self.index_pairs();
        for s in &mut self.particles.scratch {
            s.disp = DVec3::ZERO;
        }
        self.list.side_at_rebuild_cm = self.pbox.side_cm;
        // The merge and search buffers are needed only here: release them (rebuilds are rare,
        // one allocation each costs far less than the search) so that the engine holds about
        // half the memory between rebuilds.
        self.list.spare = RebuildBuffers::default();
        self.count.rebuilds += 1;
    }

    /// The particle -> pair CSR list, the ring layout and the sum chunks of the current pair
    /// list: everything derived from it (also what an engine snapshot is restored with).
    pub(crate) fn index_pairs(&mut self) {
        // CSR particle -> pairs, entries (pair << 2) | far << 1 | is_j, in pair order (far:
        // below, set for the pairs the pipelined pass's ring does not cover).
        assert!(
            self.list.pairs.len() < 1 << 30,
            "more than 2^30 candidate pairs"
        );
        let n = self.particles.pos.len();
        self.list.csr_start.clear();
        self.list.csr_start.resize(n + 1, 0);
        for p in &self.list.pairs {
            self.list.csr_start[p.i as usize + 1] += 1;
            self.list.csr_start[p.j as usize + 1] += 1;
        }
        for k in 0..n {
            self.list.csr_start[k + 1] += self.list.csr_start[k];
        }
        self.list.csr.clear();
        self.list.csr.resize(2 * self.list.pairs.len(), 0);
        // Fill with csr_start[k] as the running cursor of particle k (it ends at the start
        // of k + 1), then shift the array back by one.
        for (k, p) in self.list.pairs.iter().enumerate() {
            let (i, j) = (p.i as usize, p.j as usize);
            self.list.csr[self.list.csr_start[i] as usize] = (k as u32) << 2;
            self.list.csr_start[i] += 1;
            self.list.csr[self.list.csr_start[j] as usize] = ((k as u32) << 2) | 1;
            self.list.csr_start[j] += 1;
        }
        // csr_start[k] now holds the end of k's range = start of k + 1; shift back.
        for k in (1..=n).rev() {
            self.list.csr_start[k] = self.list.csr_start[k - 1];
        }
        self.list.csr_start[0] = 0;
        self.layout_ring();
        let chunks = self.list.pairs.len().max(n).div_ceil(SUM_CHUNK);
        self.tally.chunk_sums.resize(chunks, 0.0);
    }
}
