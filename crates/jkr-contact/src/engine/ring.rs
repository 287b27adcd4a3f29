//! The pipelined pass's buffers (`Pipeline`): the pair-load ring, the saved loads of the
//! contacts that may break, the far pairs and the drift bound; and the ring's layout.

use super::memory::vec_bytes;
use super::pair_list::{Pair, PairLoad};

/// Monomers per block of the one-thread pipelined step (`pipelined_pair_and_kick_pass`):
/// a block's state and pair records (~1 MB) stay in L2 between its pairs and its kicks.
pub(crate) const PIPELINE_MONOMERS: usize = 2048;
/// The pipelined pass keeps the pair loads in a ring ([`ring_layout`]) from this many
/// candidate pairs on (5 MB of loads, more than twice a 2 MiB L2): 0.90-0.95 of the time
/// per step at 64k-137k monomers for 72 more instructions per monomer-step, nothing
/// measurable at 16k (docs/performance.md).
const RING_MIN_PAIRS: usize = 1 << 16;

/// The pipelined pass's buffers: the load ring, the saved loads of contacts that may break,
/// the far pairs, and the drift bound that decides which contacts are saved.
#[derive(Debug)]
pub(crate) struct Pipeline {
    /// The pipelined pass's pair loads: pair p at `ring[p & (ring.len() - 1)]`, a power of
    /// two of entries that covers all but the far pairs from their write to the kick of their
    /// second monomer (`ring_layout`); empty below `ring_min_pairs` pairs or when it would
    /// not be much smaller than the pair list, and the pass then writes `PairList::load`.
    pub(crate) ring: Vec<PairLoad>,
    /// Last loads of the contacts that may break in the coming step (`Pair::saved`), saved
    /// by the pipelined pass (`saved_next`: the contacts it marks and those of monomers that
    /// drift past the bound) and read by the next step's pass.
    pub(crate) saved_loads: Vec<PairLoad>,
    pub(crate) saved_next: Vec<PairLoad>,
    /// Monomers of the current block whose drift exceeded `dx_bound2`.
    pub(crate) over_bound: Vec<u32>,
    /// Pairs to flag with their saved-load index.
    pub(crate) to_flag: Vec<(u32, u32)>,
    /// Bound on the squared drift |dx|^2 of any monomer in the coming pipelined pass.
    pub(crate) dx_bound2: f64,
    /// `dx_bound2` is this factor squared times the last step's largest |dx|^2: 2. Any value
    /// gives the same results (a smaller one saves more contacts at the kicks, a larger one
    /// marks more in the pass); a field so that tests can push either way.
    pub(crate) drift_bound_factor: f64,
    /// Pairs the ring does not cover (`ring_layout`): the pipelined pass copies their loads
    /// to `PairList::load`, and their CSR entries carry the far bit.
    pub(crate) far_pairs: Vec<u32>,
    /// The smallest pair list that gets a ring ([`RING_MIN_PAIRS`]; a field so that tests
    /// can give small systems one).
    pub(crate) ring_min_pairs: usize,
}

impl Pipeline {
    /// No ring yet (the first rebuild sizes it), no drift bound.
    pub(crate) fn new() -> Self {
        Self {
            ring: Vec::new(),
            saved_loads: Vec::new(),
            saved_next: Vec::new(),
            over_bound: Vec::new(),
            to_flag: Vec::new(),
            dx_bound2: f64::INFINITY,
            drift_bound_factor: 2.0,
            far_pairs: Vec::new(),
            ring_min_pairs: RING_MIN_PAIRS,
        }
    }

    /// Heap bytes of the buffers (capacities).
    pub(crate) fn heap_bytes(&self) -> usize {
        let Self {
            ring,
            saved_loads,
            saved_next,
            over_bound,
            to_flag,
            dx_bound2: _,
            drift_bound_factor: _,
            far_pairs,
            ring_min_pairs: _,
        } = self;
        vec_bytes(ring)
            + vec_bytes(saved_loads)
            + vec_bytes(saved_next)
            + vec_bytes(over_bound)
            + vec_bytes(to_flag)
            + vec_bytes(far_pairs)
    }
}

/// The pipelined pass's load ring: its length R (a power of two; 0 for none) and the "far"
/// pairs, which it does not cover, in pair order. Pair p is written with the pairs of the
/// block of its monomer i and read by the kicks of that block and of the block of j
/// (`PIPELINE_MONOMERS` monomers each); p + R is written with its own i's block, so the ring
/// covers p if R >= span(p) = (first pair of the block after j's) - p. The monomer numbering
/// keeps contact partners close (aggregate-gen numbers them in reverse Cuthill-McKee order),
/// but a candidate pair of the pair list need not be a contact, and a few are far apart in
/// index: R is the smallest power of two that covers all but 1/64 of the pairs (and at least
/// one block's pairs), the others keep their loads in `PairList::load` as well. No ring when R
/// would be more than half the pair list.
pub(crate) fn ring_layout(pairs: &[Pair], n: usize) -> (usize, Vec<u32>) {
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
