//! Which pebble units the points to run need, per material, and how many are still missing.

use std::collections::BTreeMap;

use super::super::grid::{PebbleKind, Point};
use super::context::Runner;

/// The preparation chain of one (material, realization).
#[derive(Debug, Default)]
pub(super) struct MaterialNeeds {
    /// phi_s -> the pebble kinds needed there.
    pub(super) at: BTreeMap<OrdF64, Vec<PebbleKind>>,
}

/// An f64 key with a total order (phi_s values are finite; validated by the config).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct OrdF64(pub(super) f64);
impl Eq for OrdF64 {}
impl PartialOrd for OrdF64 {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for OrdF64 {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

impl Runner<'_> {
    /// Which pebbles the given points need, per (material, realization).
    pub(super) fn needs(
        &self,
        points: &[impl std::borrow::Borrow<Point>],
    ) -> BTreeMap<(usize, u32), MaterialNeeds> {
        let mut needs: BTreeMap<(usize, u32), MaterialNeeds> = BTreeMap::new();
        for p in points {
            let key = &p.borrow().pebble;
            let kinds = needs
                .entry((key.material_index, key.realization))
                .or_default()
                .at
                .entry(OrdF64(key.phi_s))
                .or_default();
            if !kinds.contains(&key.kind) {
                kinds.push(key.kind);
            }
        }
        needs
    }

    /// The phi_s values whose cells must exist for the needed pebbles: with chained
    /// compression every grid phi_s up to the largest needed one.
    pub(super) fn cell_phis(&self, mi: usize, needs: &MaterialNeeds) -> Vec<f64> {
        let Some(max) = needs.at.keys().next_back().map(|k| k.0) else {
            return Vec::new();
        };
        if self.cfg.pebbles.chain_compression {
            self.cfg.materials[mi]
                .phi_s
                .iter()
                .copied()
                .filter(|p| *p <= max)
                .collect()
        } else {
            needs.at.keys().map(|k| k.0).collect()
        }
    }

    /// Units (BCCA, cells, carved pebbles) that `needs` requires and that are not published.
    pub(super) fn pending_units(&self, needs: &BTreeMap<(usize, u32), MaterialNeeds>) -> usize {
        let mut n = 0;
        for (&(mi, r), need) in needs {
            let mut any_cell_pending = false;
            for phi in self.cell_phis(mi, need) {
                if !self.unit_done(&self.cell_id(mi, phi, r)) {
                    n += 1;
                    any_cell_pending = true;
                }
            }
            if any_cell_pending && !self.unit_done(&self.bcca_id(mi, r)) {
                n += 1;
            }
            for (phi, kinds) in &need.at {
                for &kind in kinds {
                    if !self.unit_done(&self.pebble_key(mi, phi.0, kind, r).id()) {
                        n += 1;
                    }
                }
            }
        }
        n
    }
}
