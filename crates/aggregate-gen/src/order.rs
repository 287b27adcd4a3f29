//! Monomer numbering for cache locality in the engine.
//!
//! The engine's pair pass reads the state of both monomers of every pair, and the per-monomer
//! pass gathers the loads of each monomer's pairs. When contact partners have nearby indices
//! these reads hit cache lines that are already loaded; when they are numbered far apart
//! (files from particle-cluster growth, where each new monomer sticks to a random earlier
//! one), nearly every read of the far partner misses the cache.
//!
//! Two renumberings are offered. *Morton* (Z-curve) order of cells of side 2 r0 puts most
//! partners within a few indices (median |i - j| = 5 on the benchmark aggregate) but keeps a
//! tail of pairs that straddle the curve's big octant boundaries: 6 % of the pairs of a
//! 137 000-monomer aggregate are more than 2048 indices apart, 1 % more than 32 768, and
//! on systems larger than the cache each of those reads waits for main memory. *Reverse
//! Cuthill-McKee* (RCM) numbers the contact graph breadth first from a peripheral monomer
//! (Cuthill & McKee 1969; George & Liu 1981, ch. 4), which bounds |i - j| by about two
//! widths of the breadth-first front: every partner of monomer i lies in a window of a few
//! thousand indices around i (max |i - j| 567 at 16 000 monomers, 2170 at 137 000), which
//! the cache holds while the pair pass sweeps through it. RCM is the default: against
//! Morton the engine took 0.80-0.84 of the time per step at 137 000 monomers and 0.91-0.97
//! at 16 000 (docs/performance.md, "RCM numbering"). LAMMPS sorts its atoms spatially
//! for the same reason (`atom_modify sort`, on by default). Aggregates grown here (BCCA)
//! are numbered cluster by cluster, which is local too; the eight-cell pebble of `carve`
//! is renumbered in RCM order (its tiles are numbered copy after copy).

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use glam::DVec3;
use serde_json::json;

use crate::format::{Aggregate, ContactRecord};

/// Numbering of the monomers of an imported aggregate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MonomerOrder {
    /// Renumbered in reverse Cuthill-McKee order of the contact graph (the file's ids are
    /// kept in the provenance).
    #[default]
    Rcm,
    /// Renumbered in Morton order of 2 r0 cells (the file's ids are kept in the provenance).
    Morton,
    /// In the file's order (ascending atom id for LAMMPS data, line order for XYZ).
    File,
}

impl MonomerOrder {
    /// The name used on the command line and in the provenance.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rcm => "rcm",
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
            "rcm" => Ok(Self::Rcm),
            "morton" => Ok(Self::Morton),
            "file" => Ok(Self::File),
            other => Err(format!(
                "unknown monomer order '{other}': use rcm, morton or file"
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

/// The monomers `0..n` in reverse Cuthill-McKee order of the graph with edges `edges`
/// (pairs of monomer indices below `n`; duplicates and self-loops are harmless).
///
/// Each connected component is numbered breadth first from a pseudo-peripheral monomer (the
/// George-Liu search: start at a monomer of least degree, restart from a least-degree monomer
/// of the last breadth-first level while that lengthens the level structure), neighbours in
/// increasing degree, ties by index; the whole sequence is then reversed. Components come
/// in the order of their lowest-numbered monomer (before the reversal). Deterministic: the
/// result depends only on `n` and the edge set.
pub(crate) fn rcm_order(n: usize, edges: &[(usize, usize)]) -> Vec<usize> {
    // Adjacency in CSR form, each list sorted by (degree, index).
    let mut deg = vec![0usize; n];
    for &(a, b) in edges {
        if a != b {
            deg[a] += 1;
            deg[b] += 1;
        }
    }
    let mut start = vec![0usize; n + 1];
    for k in 0..n {
        start[k + 1] = start[k] + deg[k];
    }
    let mut fill = start[..n].to_vec();
    let mut adj = vec![0usize; start[n]];
    for &(a, b) in edges {
        if a != b {
            adj[fill[a]] = b;
            fill[a] += 1;
            adj[fill[b]] = a;
            fill[b] += 1;
        }
    }
    for k in 0..n {
        let list = &mut adj[start[k]..start[k + 1]];
        list.sort_unstable_by_key(|&v| (deg[v], v));
    }
    let neighbours = |k: usize| &adj[start[k]..start[k + 1]];

    // Breadth first from `root` through its component: fills `order` (the visit order) and
    // `level` (each visited monomer's distance from `root`, non-decreasing along `order`).
    // `mark` holds the number of the pass that last visited each monomer.
    let mut mark = vec![0u32; n];
    let mut pass = 0u32;
    let mut bfs = |root: usize, order: &mut Vec<usize>, level: &mut Vec<usize>| {
        pass += 1;
        order.clear();
        level.clear();
        mark[root] = pass;
        order.push(root);
        level.push(0);
        let mut head = 0;
        while head < order.len() {
            let (u, l) = (order[head], level[head]);
            head += 1;
            for &v in neighbours(u) {
                if mark[v] != pass {
                    mark[v] = pass;
                    order.push(v);
                    level.push(l + 1);
                }
            }
        }
    };
    let mut placed = vec![false; n];
    let mut out = Vec::with_capacity(n);
    let (mut order, mut level) = (Vec::new(), Vec::new());
    for first in 0..n {
        if placed[first] {
            continue;
        }
        // The component of `first`: its least-degree monomer starts the peripheral search.
        bfs(first, &mut order, &mut level);
        let mut root = *order.iter().min_by_key(|&&v| (deg[v], v)).unwrap_or(&first);
        bfs(root, &mut order, &mut level);
        // George & Liu (1981), 4.3.2: a few restarts reach a pseudo-peripheral monomer.
        for _ in 0..8 {
            let depth = *level.last().unwrap_or(&0);
            let last = level.partition_point(|&l| l < depth);
            let cand = *order[last..]
                .iter()
                .min_by_key(|&&v| (deg[v], v))
                .unwrap_or(&root);
            let (mut o2, mut l2) = (Vec::new(), Vec::new());
            bfs(cand, &mut o2, &mut l2);
            if *l2.last().unwrap_or(&0) <= depth {
                break;
            }
            (root, order, level) = (cand, o2, l2);
        }
        // The breadth-first visit with neighbours by increasing degree is Cuthill-McKee.
        for &v in &order {
            placed[v] = true;
        }
        out.extend_from_slice(&order);
    }
    out.reverse();
    out
}

/// `agg` with its monomers renumbered: monomer k of the result is monomer `order[k]` of
/// `agg` (a permutation). Contacts keep their history; where the new numbers would reverse a
/// pair its ends are swapped as the engine does (pointers exchanged, image shift negated,
/// twist angle unchanged: e -> -e and omega_i - omega_j flip together), and the list is
/// sorted by (i, j, shift). Fresh contacts along the centre line come out bit for bit as if
/// they had been made on the renumbered positions (x_i - x_j is exactly -(x_j - x_i)).
pub(crate) fn permuted(agg: &Aggregate, order: &[usize]) -> Aggregate {
    let mut new_id = vec![0usize; order.len()];
    for (k, &old) in order.iter().enumerate() {
        new_id[old] = k;
    }
    let pick = |v: &[DVec3]| order.iter().map(|&k| v[k]).collect::<Vec<_>>();
    let mut out = agg.clone();
    out.state.positions_cm = pick(&agg.state.positions_cm);
    out.state.velocities_cm_s = pick(&agg.state.velocities_cm_s);
    out.state.angular_velocities_rad_s = pick(&agg.state.angular_velocities_rad_s);
    out.state.contacts = agg
        .state
        .contacts
        .iter()
        .map(|c| {
            let (i, j) = (new_id[c.i], new_id[c.j]);
            if i < j {
                ContactRecord { i, j, ..*c }
            } else {
                ContactRecord {
                    i: j,
                    j: i,
                    shift: [-c.shift[0], -c.shift[1], -c.shift[2]],
                    n_i: c.n_j,
                    n_j: c.n_i,
                    twist_rad: c.twist_rad,
                }
            }
        })
        .collect();
    out.state.contacts.sort_by_key(|c| (c.i, c.j, c.shift));
    out
}

/// `agg` renumbered in reverse Cuthill-McKee order of its contacts ([`rcm_order`],
/// [`permuted`]), and that order.
pub(crate) fn rcm_renumbered(agg: &Aggregate) -> (Aggregate, Vec<usize>) {
    let edges: Vec<(usize, usize)> = agg.state.contacts.iter().map(|c| (c.i, c.j)).collect();
    let order = rcm_order(agg.monomers(), &edges);
    (permuted(agg, &order), order)
}

/// An imported aggregate (in the file's order, with its contacts) renumbered in
/// `order` (the importers' `ImportOptions::order`), and the provenance entries that record it ("monomer_order", and
/// "file_ids" = the file id of each monomer in the new numbering when it differs from the
/// file's). RCM numbers the graph of the contacts.
pub(crate) fn renumber(
    order: MonomerOrder,
    agg: Aggregate,
    ids: &[i64],
    p: &mut BTreeMap<String, serde_json::Value>,
) -> Aggregate {
    p.insert("monomer_order".into(), json!(order.name()));
    let perm = match order {
        MonomerOrder::File => return agg,
        MonomerOrder::Rcm => {
            let edges: Vec<(usize, usize)> =
                agg.state.contacts.iter().map(|c| (c.i, c.j)).collect();
            rcm_order(agg.monomers(), &edges)
        }
        MonomerOrder::Morton => morton_order(&agg.state.positions_cm, 2.0 * agg.material.r0_cm),
    };
    if perm.iter().enumerate().all(|(k, &m)| k == m) {
        return agg;
    }
    p.insert(
        "file_ids".into(),
        json!(perm.iter().map(|&m| ids[m]).collect::<Vec<_>>()),
    );
    permuted(&agg, &perm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Largest |position(a) - position(b)| over the edges (the bandwidth of the numbering).
    fn bandwidth(order: &[usize], edges: &[(usize, usize)]) -> usize {
        let mut at = vec![0usize; order.len()];
        for (k, &v) in order.iter().enumerate() {
            at[v] = k;
        }
        edges
            .iter()
            .map(|&(a, b)| at[a].abs_diff(at[b]))
            .max()
            .unwrap_or(0)
    }

    /// A path whose monomers are numbered out of order (k -> 17 k mod 50, a bijection)
    /// comes back in path order: bandwidth 1, the least possible.
    #[test]
    fn rcm_straightens_a_shuffled_path() {
        let label = |k: usize| (17 * k) % 50;
        let edges: Vec<_> = (0..49).map(|k| (label(k), label(k + 1))).collect();
        let order = rcm_order(50, &edges);
        assert_eq!(bandwidth(&order, &edges), 1);
        // In the shuffled labels the same path has bandwidth 33 (steps of 17 or -33).
        assert_eq!(bandwidth(&(0..50).collect::<Vec<_>>(), &edges), 33);
    }

    /// A 5 x 30 strip of a square lattice, shuffled: a breadth-first numbering puts the two
    /// ends of every edge in the same or neighbouring levels, so its bandwidth is at most
    /// twice the widest level; from a corner of the strip (where the peripheral search
    /// ends) the levels are anti-diagonals of at most 5 monomers, so the bound is 10, against
    /// 115 for the shuffled numbering (neighbours 37 or 185 = 35 mod 150 labels apart).
    #[test]
    fn rcm_bandwidth_of_a_strip_is_bounded_by_its_width() {
        let (w, h) = (5usize, 30usize);
        let n = w * h;
        let label = |x: usize, y: usize| (37 * (y * w + x)) % n;
        let mut edges = Vec::new();
        for y in 0..h {
            for x in 0..w {
                if x + 1 < w {
                    edges.push((label(x, y), label(x + 1, y)));
                }
                if y + 1 < h {
                    edges.push((label(x, y), label(x, y + 1)));
                }
            }
        }
        let order = rcm_order(n, &edges);
        let bw = bandwidth(&order, &edges);
        assert!(bw <= 2 * w, "bandwidth {bw}");
        assert_eq!(bandwidth(&(0..n).collect::<Vec<_>>(), &edges), 115);
    }

    /// A chain of 40 monomers along x numbered out of order, with contact pointers set
    /// apart per monomer: after the renumbering every contact joins the same two monomers
    /// (found by position) with the same pointer on each, i < j, sorted, the bandwidth 1.
    #[test]
    fn rcm_renumbered_keeps_every_contact_and_its_history() {
        let m = jkr_contact::Material::ice();
        let r0 = m.r0_cm;
        let label = |k: usize| (13 * k) % 40;
        let mut pos = vec![DVec3::ZERO; 40];
        for k in 0..40 {
            pos[label(k)] = DVec3::new(2.0 * r0 * k as f64, 0.0, 0.0);
        }
        let mut agg = Aggregate::at_rest(m, pos);
        for k in 0..39 {
            let (a, b) = (label(k), label(k + 1));
            // Pointers tilted by a per-contact angle, so that each end is recognisable.
            let t = 0.01 * k as f64;
            let e = DVec3::new(t.cos(), t.sin(), 0.0);
            let (i, j, n_i, n_j) = if a < b { (a, b, e, -e) } else { (b, a, -e, e) };
            agg.state.contacts.push(ContactRecord {
                i,
                j,
                shift: [0; 3],
                n_i,
                n_j,
                twist_rad: 0.1 * k as f64,
            });
        }
        agg.state.contacts.sort_by_key(|c| (c.i, c.j));
        agg.validate().unwrap();
        let (out, order) = rcm_renumbered(&agg);
        out.validate().unwrap();
        assert!(out
            .state
            .contacts
            .windows(2)
            .all(|w| (w[0].i, w[0].j) < (w[1].i, w[1].j)));
        let edges: Vec<_> = out.state.contacts.iter().map(|c| (c.i, c.j)).collect();
        assert_eq!(bandwidth(&(0..40).collect::<Vec<_>>(), &edges), 1);
        for (k, &old) in order.iter().enumerate() {
            assert_eq!(out.state.positions_cm[k], agg.state.positions_cm[old]);
        }
        // The same contacts keyed by the positions of their ends, pointer with each end.
        let key = |a: &Aggregate, c: &ContactRecord| {
            let (pi, pj) = (a.state.positions_cm[c.i].x, a.state.positions_cm[c.j].x);
            if pi < pj {
                (
                    pi.to_bits(),
                    pj.to_bits(),
                    c.n_i.to_array(),
                    c.n_j.to_array(),
                    c.twist_rad.to_bits(),
                )
            } else {
                (
                    pj.to_bits(),
                    pi.to_bits(),
                    c.n_j.to_array(),
                    c.n_i.to_array(),
                    c.twist_rad.to_bits(),
                )
            }
        };
        let mut want: Vec<_> = agg.state.contacts.iter().map(|c| key(&agg, c)).collect();
        let mut got: Vec<_> = out.state.contacts.iter().map(|c| key(&out, c)).collect();
        want.sort_by(|a, b| a.partial_cmp(b).unwrap());
        got.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(got, want);
    }

    proptest! {
        /// Any graph (duplicated edges and self-loops included): the order is a permutation,
        /// every connected component occupies consecutive positions (each is numbered
        /// breadth first in one piece), and the order does not depend on how the edges are
        /// listed.
        #[test]
        fn rcm_is_a_permutation_with_contiguous_components(
            n in 1usize..60,
            raw in prop::collection::vec((0usize..60, 0usize..60), 0..120),
        ) {
            let edges: Vec<_> = raw.iter().map(|&(a, b)| (a % n, b % n)).collect();
            let order = rcm_order(n, &edges);
            let mut seen = order.clone();
            seen.sort_unstable();
            prop_assert_eq!(seen, (0..n).collect::<Vec<_>>());
            // Component labels by repeated relaxation (small graphs).
            let mut comp: Vec<usize> = (0..n).collect();
            loop {
                let mut changed = false;
                for &(a, b) in &edges {
                    let m = comp[a].min(comp[b]);
                    if comp[a] != m || comp[b] != m {
                        comp[a] = m;
                        comp[b] = m;
                        changed = true;
                    }
                }
                if !changed {
                    break;
                }
            }
            let mut finished = std::collections::HashSet::new();
            for w in order.windows(2) {
                if comp[w[0]] != comp[w[1]] {
                    prop_assert!(finished.insert(comp[w[0]]), "component split: {:?}", order);
                }
            }
            prop_assert!(!finished.contains(&comp[*order.last().unwrap()]));
            let mut rev: Vec<_> = edges.iter().rev().map(|&(a, b)| (b, a)).collect();
            rev.extend_from_slice(&edges);
            prop_assert_eq!(rcm_order(n, &rev), order);
        }
    }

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
