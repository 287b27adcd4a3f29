//! Monomer numbering along a space-filling curve, for cache locality in the engine.
//!
//! The engine's pair pass reads the state of both monomers of every pair, and the per-monomer
//! pass gathers the loads of each monomer's pairs. When contact partners have nearby indices
//! these reads hit cache lines that are already loaded; when they are numbered far apart
//! (files from particle-cluster growth, where each new monomer sticks to a random earlier
//! one), nearly every read of the far partner misses the cache. Renumbering in Morton
//! (Z-curve) order of cells of side 2 r0 puts most partners within a few dozen indices and
//! makes the same aggregate run ~15-20 % faster (docs/performance.md). LAMMPS does the
//! equivalent internally (`atom_modify sort`, on by default). Aggregates grown here (BCCA)
//! are already numbered cluster by cluster, which is as local.

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use glam::DVec3;
use serde_json::json;

/// Numbering of the monomers of an imported aggregate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MonomerOrder {
    /// Renumbered in Morton order of 2 r0 cells (the file's ids are kept in the provenance).
    #[default]
    Morton,
    /// In the file's order (ascending atom id for LAMMPS data, line order for XYZ).
    File,
}

impl MonomerOrder {
    /// The name used on the command line and in the provenance.
    pub fn name(self) -> &'static str {
        match self {
            Self::Morton => "morton",
            Self::File => "file",
        }
    }
}

impl fmt::Display for MonomerOrder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for MonomerOrder {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "morton" => Ok(Self::Morton),
            "file" => Ok(Self::File),
            other => Err(format!(
                "unknown monomer order '{other}': use morton or file"
            )),
        }
    }
}

/// Bits per axis of the Morton key (3 x 21 = 63 bits).
const MORTON_BITS: u32 = 21;

/// Spreads the low 21 bits of `v` to every third bit.
fn spread_bits(v: u64) -> u64 {
    let mut x = v & ((1 << MORTON_BITS) - 1);
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// The Morton key of a cell: the bits of x, y and z interleaved (x lowest).
fn morton_key(x: u64, y: u64, z: u64) -> u64 {
    spread_bits(x) | (spread_bits(y) << 1) | (spread_bits(z) << 2)
}

/// The indices of `positions_cm` in Morton order of cubic cells of side `cell_cm` counted from
/// the lowest corner of the positions; monomers in the same cell keep their relative order.
/// Cells beyond 2^21 per axis (an extent over 2^21 cells) share the last cell index, which
/// only makes the order less local, never wrong. Non-finite positions or a non-positive cell
/// give the identity order.
pub(crate) fn morton_order(positions_cm: &[DVec3], cell_cm: f64) -> Vec<usize> {
    let identity: Vec<usize> = (0..positions_cm.len()).collect();
    if !(cell_cm.is_finite() && cell_cm > 0.0) || positions_cm.iter().any(|p| !p.is_finite()) {
        return identity;
    }
    let lo = positions_cm
        .iter()
        .fold(DVec3::splat(f64::INFINITY), |a, &p| a.min(p));
    let max_cell = ((1u64 << MORTON_BITS) - 1) as f64;
    let key = |p: DVec3| {
        let c = ((p - lo) / cell_cm)
            .floor()
            .clamp(DVec3::ZERO, DVec3::splat(max_cell));
        morton_key(c.x as u64, c.y as u64, c.z as u64)
    };
    let keys: Vec<u64> = positions_cm.iter().map(|&p| key(p)).collect();
    let mut order = identity;
    order.sort_by_key(|&k| keys[k]);
    order
}

/// `positions`, `velocities`, `spins` and the file's `ids` renumbered in `order`, and the
/// provenance entries that record it ("monomer_order", and "file_ids" = the file id of each
/// monomer in the new numbering when it differs from the file's).
pub(crate) fn renumber(
    order: MonomerOrder,
    r0_cm: f64,
    positions: Vec<DVec3>,
    velocities: Vec<DVec3>,
    spins: Vec<DVec3>,
    ids: Vec<i64>,
    p: &mut BTreeMap<String, serde_json::Value>,
) -> (Vec<DVec3>, Vec<DVec3>, Vec<DVec3>) {
    p.insert("monomer_order".into(), json!(order.name()));
    if order == MonomerOrder::File {
        return (positions, velocities, spins);
    }
    let perm = morton_order(&positions, 2.0 * r0_cm);
    if perm.iter().enumerate().all(|(k, &m)| k == m) {
        return (positions, velocities, spins);
    }
    p.insert(
        "file_ids".into(),
        json!(perm.iter().map(|&m| ids[m]).collect::<Vec<_>>()),
    );
    let pick = |v: &[DVec3]| perm.iter().map(|&m| v[m]).collect::<Vec<_>>();
    (pick(&positions), pick(&velocities), pick(&spins))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Z-curve interleaves x, y, z bits: (1, 0, 0) -> 1, (0, 1, 0) -> 2, (0, 0, 1) -> 4,
    /// (3, 3, 3) -> 63 (definition of the Morton key).
    #[test]
    fn spread_bits_interleaves() {
        assert_eq!(spread_bits(1), 1);
        assert_eq!(spread_bits(0b11), 0b1001);
        assert_eq!(spread_bits((1 << 21) - 1).count_ones(), 21);
        assert_eq!(morton_key(1, 0, 0), 1);
        assert_eq!(morton_key(0, 1, 0), 2);
        assert_eq!(morton_key(0, 0, 1), 4);
        assert_eq!(morton_key(3, 3, 3), 63);
    }

    /// A shuffled 8 x 8 x 8 lattice (one point per cell) comes back as a permutation in which
    /// every aligned block of 8 consecutive indices is one 2 x 2 x 2 cube (Z-curve property).
    #[test]
    fn lattice_blocks_are_cubes() {
        let mut pts = Vec::new();
        for k in 0..512u64 {
            // A fixed shuffle (multiplication by an odd number mod 512 is a bijection).
            let m = (k * 173) % 512;
            pts.push(DVec3::new((m % 8) as f64, ((m / 8) % 8) as f64, (m / 64) as f64) + 0.5);
        }
        let order = morton_order(&pts, 1.0);
        let mut seen = order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..512).collect::<Vec<_>>());
        for block in order.chunks(8) {
            let lo = block.iter().fold(DVec3::splat(9.0), |a, &k| a.min(pts[k]));
            let hi = block.iter().fold(DVec3::splat(-1.0), |a, &k| a.max(pts[k]));
            assert_eq!(hi - lo, DVec3::ONE, "block {block:?}");
        }
    }

    #[test]
    fn degenerate_input_gives_identity() {
        let pts = vec![DVec3::new(1.0, 0.0, 0.0), DVec3::ZERO];
        assert_eq!(morton_order(&pts, 0.0), vec![0, 1]);
        assert_eq!(morton_order(&[DVec3::NAN, DVec3::ZERO], 1.0), vec![0, 1]);
        assert_eq!(morton_order(&pts, 1.0), vec![1, 0]);
        assert!(morton_order(&[], 1.0).is_empty());
    }
}
