//! The candidate pair list's data: pair records with their contact states, the per-pair
//! loads, damping forces and dissipation tallies, the particle -> pair CSR index, and the
//! rebuild's scratch buffers (the rebuild itself is `rebuild.rs`).

use glam::DVec3;

use super::memory::vec_bytes;
use super::neighbors::{NeighborSearch, PairKey};
use crate::pair::ContactState;

/// One candidate pair of the pair list (closer than 2 r0 + skin at the last rebuild),
/// with its contact state if the two monomers are in contact.
///
/// 72 bytes: the contact flag and the image shift share the word of i and j (an
/// `Option<ContactState>` adds an 8-byte tag, and i32 shifts 12 bytes: 88 in all), and the
/// saved-load index fills the word before the state; the pair pass reads and writes every
/// record once per step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Pair {
    pub(crate) i: u32,
    pub(crate) j: u32,
    /// Image of j: x_j + shift L. Positions are wrapped into [0, L) and a candidate pair is
    /// shorter than L/2 (the box is at least two cutoffs), so the neighbour search gives -1,
    /// 0 or 1; wraps keep a pair's image, and only a contact kept across a large jump of the
    /// side (`set_box_side`, whose per-monomer wrap is an i8 too) can carry more.
    pub(crate) shift: [i8; 3],
    pub(crate) in_contact: bool,
    /// 1 + the index in `Pipeline::saved_loads` of this contact's last loads when the
    /// pipelined pass found that it may break in the coming step (its break correction reads
    /// them, and the pipelined pass keeps the pair loads only in a ring), `MARKED` between
    /// the pass that marks it and the saving, 0 otherwise. Read only by the pipelined pass,
    /// cleared by every pair pass.
    pub(crate) saved: u32,
    /// The contact state; meaningless unless `in_contact`.
    pub(crate) state: ContactState,
}

const _: () = assert!(std::mem::size_of::<Pair>() == 72);

/// `Pair::saved` of a contact the pass marked as possibly breaking in the next step.
pub(crate) const MARKED: u32 = u32::MAX;

impl Pair {
    pub(crate) fn new((i, j, shift): PairKey) -> Self {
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

    pub(crate) fn key(&self) -> PairKey {
        (self.i, self.j, self.shift_i32())
    }

    pub(crate) fn shift_i32(&self) -> [i32; 3] {
        self.shift.map(i32::from)
    }

    #[inline(always)]
    pub(crate) fn contact(&self) -> Option<&ContactState> {
        self.in_contact.then_some(&self.state)
    }

    #[inline(always)]
    pub(crate) fn contact_mut(&mut self) -> Option<&mut ContactState> {
        self.in_contact.then_some(&mut self.state)
    }

    pub(crate) fn set_contact(&mut self, st: Option<ContactState>) {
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
pub(crate) struct PairLoad {
    /// Conservative force on i (JKR normal + sliding); j gets its negative. (The damping
    /// force on i is in the parallel `PairList::damping`, untouched when k_n = 0.)
    pub(crate) force_i: DVec3,
    pub(crate) torque_i: DVec3,
    pub(crate) torque_j: DVec3,
    /// tau - dt/2 of this step's make/break event, 0 without one.
    pub(crate) event_k: f64,
}

/// The candidate pair list with its per-pair arrays (aligned with `pairs`) and the
/// particle -> pair CSR index.
#[derive(Debug)]
pub(crate) struct PairList {
    /// Sorted by (i, j, shift), i < j.
    pub(crate) pairs: Vec<Pair>,
    pub(crate) load: Vec<PairLoad>,
    /// Damping force on i of each pair (j gets its negative), aligned with `load`.
    pub(crate) damping: Vec<DVec3>,
    /// Energy dissipated by each pair (rolling, sliding, twisting, breaking) since it entered
    /// the pair list; folded into `Tallies::folded_erg` when it leaves. Apart from `pairs`
    /// because it is written only at plastic corrections and breaks: the pair pass streams
    /// 88 instead of 120 bytes of pair state per pair.
    pub(crate) dissipated: Vec<[f64; 4]>,
    /// Monomer k's CSR entries are `csr[csr_start[k]..csr_start[k + 1]]`, each
    /// `(pair << 2) | far << 1 | is_j`, in pair order.
    pub(crate) csr_start: Vec<u32>,
    pub(crate) csr: Vec<u32>,
    /// The pair list's skin (cm): a rebuild when a pair may have closed by more.
    pub(crate) skin_cm: f64,
    /// 2 r0 + skin (cm): the candidate distance.
    pub(crate) cutoff_cm: f64,
    /// The box side at the last rebuild (cm).
    pub(crate) side_at_rebuild_cm: f64,
    pub(crate) spare: RebuildBuffers,
}

/// The rebuild's merge and search buffers: used only inside `rebuild_pair_list`, which
/// releases them afterwards (rebuilds are rare; the engine holds about half the memory).
#[derive(Debug, Default)]
pub(crate) struct RebuildBuffers {
    pub(crate) pairs: Vec<Pair>,
    pub(crate) load: Vec<PairLoad>,
    pub(crate) damping: Vec<DVec3>,
    pub(crate) dissipated: Vec<[f64; 4]>,
    /// The neighbour search's candidate pairs.
    pub(crate) keys: Vec<PairKey>,
    /// Co-sorting permutation of the old pairs.
    pub(crate) perm: Vec<u32>,
    pub(crate) search: NeighborSearch,
}

impl PairList {
    /// An empty list with the given skin, cutoff and box side.
    pub(crate) fn new(skin_cm: f64, cutoff_cm: f64, side_cm: f64) -> Self {
        Self {
            pairs: Vec::new(),
            load: Vec::new(),
            damping: Vec::new(),
            dissipated: Vec::new(),
            csr_start: Vec::new(),
            csr: Vec::new(),
            skin_cm,
            cutoff_cm,
            side_at_rebuild_cm: side_cm,
            spare: RebuildBuffers::default(),
        }
    }

    /// Heap bytes of the pair arrays, the CSR index and the rebuild buffers (capacities).
    pub(crate) fn heap_bytes(&self) -> usize {
        let Self {
            pairs,
            load,
            damping,
            dissipated,
            csr_start,
            csr,
            skin_cm: _,
            cutoff_cm: _,
            side_at_rebuild_cm: _,
            spare,
        } = self;
        vec_bytes(pairs)
            + vec_bytes(load)
            + vec_bytes(damping)
            + vec_bytes(dissipated)
            + vec_bytes(csr_start)
            + vec_bytes(csr)
            + spare.heap_bytes()
    }
}

impl RebuildBuffers {
    /// Heap bytes of the buffers (capacities), with the neighbour search's.
    fn heap_bytes(&self) -> usize {
        let Self {
            pairs,
            load,
            damping,
            dissipated,
            keys,
            perm,
            search,
        } = self;
        vec_bytes(pairs)
            + vec_bytes(load)
            + vec_bytes(damping)
            + vec_bytes(dissipated)
            + vec_bytes(keys)
            + vec_bytes(perm)
            + search.memory_bytes()
    }
}
