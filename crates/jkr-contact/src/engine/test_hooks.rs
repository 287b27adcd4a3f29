//! Hooks for the tests that check which code path a run took (`tests/threads.rs`): counts of
//! the parallel neighbour searches and of the ring passes, and the ring threshold made small.
//! Hidden from the docs; no physics, and the results do not depend on them.

use super::Engine;

/// How often a run took each of the engine's size-dependent paths since construction.
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PathCounts {
    /// Pair-list rebuilds (the initial one included).
    pub rebuilds: u64,
    /// Neighbour searches that ran in parallel blocks (from 4096 monomers, `neighbors.rs`).
    pub parallel_searches: u64,
    /// Pipelined passes (one thread, open box, no damping) that kept the pair loads in the
    /// ring (from 65 536 candidate pairs, `ring.rs`).
    pub ring_passes: u64,
}

impl Engine {
    /// The path counts of this engine (a test hook).
    #[doc(hidden)]
    pub fn path_counts(&self) -> PathCounts {
        PathCounts {
            rebuilds: self.count.rebuilds,
            parallel_searches: self.count.parallel_searches,
            ring_passes: self.count.ring_passes,
        }
    }

    /// Gives pair lists from `pairs` candidate pairs on a load ring (default 65 536) and
    /// rebuilds the pair list so that the ring is laid out now (a test hook: small systems
    /// then take the ring path; the pair list and the results are unchanged).
    #[doc(hidden)]
    pub fn set_ring_min_pairs(&mut self, pairs: usize) {
        self.pipe.ring_min_pairs = pairs;
        self.rebuild_pair_list();
    }
}
