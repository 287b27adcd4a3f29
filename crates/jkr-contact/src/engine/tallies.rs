//! The engine's energy accumulators (the dissipation of pairs that left the list, damping,
//! boundary work) and its counters (time, steps, rebuilds).

use super::memory::vec_bytes;

/// The energy accumulators of the ledger that no per-pair array holds.
#[derive(Debug, Default)]
pub(crate) struct Tallies {
    /// Dissipation folded from pairs that left the pair list (rolling, sliding, twisting,
    /// breaking).
    pub(crate) folded_erg: [f64; 4],
    /// Work done against the damping forces (erg).
    pub(crate) damping_erg: f64,
    /// Work done on the system by the moving box (erg).
    pub(crate) boundary_work_erg: f64,
    /// G = dU/dL at the last pair pass (`sum_boundary`).
    pub(crate) boundary_sum: f64,
    /// The fixed chunks of the deterministic sums (`det_sum`, `sum_boundary`).
    pub(crate) chunk_sums: Vec<f64>,
}

impl Tallies {
    /// Heap bytes of the chunk sums (capacity).
    pub(crate) fn heap_bytes(&self) -> usize {
        let Self {
            folded_erg: _,
            damping_erg: _,
            boundary_work_erg: _,
            boundary_sum: _,
            chunk_sums,
        } = self;
        vec_bytes(chunk_sums)
    }
}

/// Simulated time and event counts since construction.
#[derive(Debug, Default)]
pub(crate) struct Counters {
    pub(crate) time_s: f64,
    pub(crate) steps: u64,
    /// Pair-list rebuilds, the initial one included.
    pub(crate) rebuilds: u64,
    /// Neighbour searches that ran in parallel blocks (a test hook: `Engine::path_counts`).
    pub(crate) parallel_searches: u64,
    /// Pipelined passes that kept the pair loads in the ring (a test hook:
    /// `Engine::path_counts`).
    pub(crate) ring_passes: u64,
}
