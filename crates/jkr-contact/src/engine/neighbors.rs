//! Cell-list neighbour search: all pairs closer than a cutoff, open or periodic.
//!
//! Cells are at least one cutoff wide. Particles are sorted by cell key (no hashing): with at
//! most 16 cells per particle by a counting sort into a dense cell -> start table; sparser
//! grids (fractal aggregates in open space, whose bounding box is mostly empty) keep a
//! sorted key array with binary searches, so they need memory only for occupied cells.
//! Periodic boxes with fewer than three cells per side fall back to a direct search over all
//! pairs and all 27 images.
//!
//! From 4096 particles the sparse grids' comparison sort and the per-particle search run in
//! parallel (blocks of particles concatenated in order): the same list as the serial search
//! for any thread count.

use glam::DVec3;
use rayon::prelude::*;

/// Particle count from which the search runs in parallel.
const PAR_MIN_PARTICLES: usize = 4096;
/// Particles per block of the parallel search.
const SEARCH_BLOCK: usize = 1024;
/// Grids of at most this many cells per particle get a dense cell -> start table (counting
/// sort, one table lookup per row of cells); sparser ones (fractal aggregates, whose bounding
/// box is mostly empty) a sorted key array and binary searches.
const DENSE_CELLS_PER_PARTICLE: usize = 16;

/// Key of a candidate pair: i < j, image cell of j seen from i.
pub(crate) type PairKey = (u32, u32, [i32; 3]);

/// Reusable buffers of the neighbour search.
#[derive(Debug, Default)]
pub(crate) struct NeighborSearch {
    /// (cell key, particle) sorted by key.
    cells: Vec<(u64, u32)>,
    /// Dense grids: `cells` index of the first particle of each cell key (and the end).
    starts: Vec<u32>,
    /// Per-particle cell coordinates.
    coords: Vec<[i64; 3]>,
}

impl NeighborSearch {
    /// Heap bytes held by the buffers.
    pub(crate) fn memory_bytes(&self) -> usize {
        self.cells.capacity() * std::mem::size_of::<(u64, u32)>()
            + self.starts.capacity() * std::mem::size_of::<u32>()
            + self.coords.capacity() * std::mem::size_of::<[i64; 3]>()
    }

    /// Fills `out` with every pair (i < j, shift) whose distance is below `cutoff_cm`, sorted
    /// by (i, j, shift). Periodic positions must lie in [0, side). Returns whether the search
    /// ran in parallel blocks (counted for the tests, `Engine::path_counts`).
    pub(crate) fn find_pairs(
        &mut self,
        pos: &[DVec3],
        side_cm: Option<f64>,
        cutoff_cm: f64,
        out: &mut Vec<PairKey>,
    ) -> bool {
        self.find_pairs_from(pos, side_cm, cutoff_cm, out, PAR_MIN_PARTICLES)
    }

    /// [`Self::find_pairs`], parallel from `par_min` particles.
    fn find_pairs_from(
        &mut self,
        pos: &[DVec3],
        side_cm: Option<f64>,
        cutoff_cm: f64,
        out: &mut Vec<PairKey>,
        par_min: usize,
    ) -> bool {
        out.clear();
        let n = pos.len();
        if n < 2 {
            return false;
        }
        let cut2 = cutoff_cm * cutoff_cm;
        // Grid geometry.
        let (origin, cell_cm, dims) = match side_cm {
            Some(l) => {
                let m = (l / cutoff_cm).floor();
                if m < 3.0 {
                    brute_force_periodic(pos, l, cut2, out);
                    return false;
                }
                let m = m.min((1u64 << 20) as f64) as i64;
                (DVec3::ZERO, l / m as f64, [m, m, m])
            }
            None => {
                let (mut lo, mut hi) = (pos[0], pos[0]);
                for p in pos {
                    lo = lo.min(*p);
                    hi = hi.max(*p);
                }
                let ext = hi - lo;
                // Cap the grid at 2^20 cells per axis (keys fit in 60 bits).
                let cell = cutoff_cm.max(ext.max_element() / (1u64 << 20) as f64);
                let d = |e: f64| (e / cell).floor() as i64 + 1;
                (lo, cell, [d(ext.x), d(ext.y), d(ext.z)])
            }
        };
        let key = |c: [i64; 3]| (c[0] + dims[0] * (c[1] + dims[1] * c[2])) as u64;
        self.coords.clear();
        self.cells.clear();
        for (k, p) in pos.iter().enumerate() {
            let q = (*p - origin) / cell_cm;
            let c = [
                (q.x.floor() as i64).clamp(0, dims[0] - 1),
                (q.y.floor() as i64).clamp(0, dims[1] - 1),
                (q.z.floor() as i64).clamp(0, dims[2] - 1),
            ];
            self.coords.push(c);
            self.cells.push((key(c), k as u32));
        }
        let n_cells = dims.iter().map(|&d| d as u128).product::<u128>();
        let dense = n_cells <= (DENSE_CELLS_PER_PARTICLE * n) as u128;
        self.starts.clear();
        if dense {
            // Counting sort: within a cell the particles stay in index order, which is the
            // (key, index) order of the comparison sort below.
            let n_cells = n_cells as usize;
            self.starts.resize(n_cells + 1, 0);
            for &(k, _) in &self.cells {
                self.starts[k as usize + 1] += 1;
            }
            for c in 0..n_cells {
                self.starts[c + 1] += self.starts[c];
            }
            let mut sorted = vec![(0u64, 0u32); n];
            let mut next = self.starts.clone();
            for &(k, i) in &self.cells {
                sorted[next[k as usize] as usize] = (k, i);
                next[k as usize] += 1;
            }
            self.cells = sorted;
        } else if n >= par_min {
            // (key, index) pairs are unique: the parallel sort gives the serial order.
            self.cells.par_sort_unstable();
        } else {
            self.cells.sort_unstable();
        }
        let periodic = side_cm.is_some();
        let l = side_cm.unwrap_or(0.0);
        let (cells, starts, coords) = (&self.cells, &self.starts, &self.coords);
        // The entries of `cells` with keys k0..=k1 (a row of consecutive cells).
        let cell_range = |k0: u64, k1: u64| -> &[(u64, u32)] {
            if dense {
                &cells[starts[k0 as usize] as usize..starts[k1 as usize + 1] as usize]
            } else {
                let lo = cells.partition_point(|e| e.0 < k0);
                let len = cells[lo..].partition_point(|e| e.0 <= k1);
                &cells[lo..lo + len]
            }
        };
        // The pairs of particles i in `range`, in (i, j, shift) order, appended to `out`.
        // Open box: the three cells x-1..x+1 of one (y, z) row have consecutive keys, so one
        // lookup per row (9 per particle instead of 27) finds them all.
        let search_open = |range: std::ops::Range<usize>, out: &mut Vec<PairKey>| {
            for i in range {
                let start = out.len();
                let ci = coords[i];
                let (x0, x1) = ((ci[0] - 1).max(0), (ci[0] + 1).min(dims[0] - 1));
                for dz in -1..=1i64 {
                    let z = ci[2] + dz;
                    if z < 0 || z >= dims[2] {
                        continue;
                    }
                    for dy in -1..=1i64 {
                        let y = ci[1] + dy;
                        if y < 0 || y >= dims[1] {
                            continue;
                        }
                        let (k0, k1) = (key([x0, y, z]), key([x1, y, z]));
                        for &(_, j) in cell_range(k0, k1) {
                            if (j as usize) <= i {
                                continue;
                            }
                            let r = pos[j as usize] - pos[i];
                            if r.length_squared() < cut2 {
                                out.push((i as u32, j, [0; 3]));
                            }
                        }
                    }
                }
                out[start..].sort_unstable();
            }
        };
        let search_periodic = |range: std::ops::Range<usize>, out: &mut Vec<PairKey>| {
            for i in range {
                let start = out.len();
                let ci = coords[i];
                for dz in -1..=1i64 {
                    for dy in -1..=1i64 {
                        for dx in -1..=1i64 {
                            let mut c = [ci[0] + dx, ci[1] + dy, ci[2] + dz];
                            let mut shift = [0i32; 3];
                            for a in 0..3 {
                                shift[a] = c[a].div_euclid(dims[a]) as i32;
                                c[a] = c[a].rem_euclid(dims[a]);
                            }
                            let k = key(c);
                            let sh =
                                DVec3::new(shift[0] as f64, shift[1] as f64, shift[2] as f64) * l;
                            for &(_, j) in cell_range(k, k) {
                                if (j as usize) <= i {
                                    continue;
                                }
                                let r = pos[j as usize] + sh - pos[i];
                                if r.length_squared() < cut2 {
                                    out.push((i as u32, j, shift));
                                }
                            }
                        }
                    }
                }
                out[start..].sort_unstable();
            }
        };
        let search = |range: std::ops::Range<usize>, out: &mut Vec<PairKey>| {
            if periodic {
                search_periodic(range, out);
            } else {
                search_open(range, out);
            }
        };
        if n >= par_min {
            // Blocks of particles searched in parallel and concatenated in block order: the
            // same list as the serial search.
            let blocks: Vec<Vec<PairKey>> = (0..n.div_ceil(SEARCH_BLOCK))
                .into_par_iter()
                .map(|b| {
                    let mut v = Vec::new();
                    search(b * SEARCH_BLOCK..((b + 1) * SEARCH_BLOCK).min(n), &mut v);
                    v
                })
                .collect();
            out.reserve(blocks.iter().map(Vec::len).sum());
            for b in blocks {
                out.extend_from_slice(&b);
            }
            true
        } else {
            search(0..n, out);
            false
        }
    }
}

fn brute_force_periodic(pos: &[DVec3], l: f64, cut2: f64, out: &mut Vec<PairKey>) {
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            for sz in -1..=1 {
                for sy in -1..=1 {
                    for sx in -1..=1 {
                        let sh = DVec3::new(sx as f64, sy as f64, sz as f64) * l;
                        if (pos[j] + sh - pos[i]).length_squared() < cut2 {
                            out.push((i as u32, j as u32, [sx, sy, sz]));
                        }
                    }
                }
            }
        }
    }
    out.sort_unstable();
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn brute_open(pos: &[DVec3], cut: f64) -> Vec<PairKey> {
        let mut v = Vec::new();
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                if (pos[j] - pos[i]).length_squared() < cut * cut {
                    v.push((i as u32, j as u32, [0; 3]));
                }
            }
        }
        v
    }

    /// Two blobs far apart: a grid with far more than 16 cells per particle (the sorted-key
    /// search), open and periodic (the second blob across the x faces from the first).
    #[test]
    fn sparse_grid_search_matches_brute_force() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
        let mut blob = |c: DVec3, n: usize| -> Vec<DVec3> {
            (0..n)
                .map(|_| c + DVec3::new(rng.random(), rng.random(), rng.random()) * 8.0)
                .collect()
        };
        let a = blob(DVec3::ZERO, 200);
        let mut pos = a.clone();
        pos.extend(blob(DVec3::splat(91.99), 200));
        let mut ns = NeighborSearch::default();
        let mut out = Vec::new();
        ns.find_pairs(&pos, None, 1.3, &mut out);
        assert!(ns.starts.is_empty(), "dense table for a sparse grid");
        assert!(out.len() > 300);
        assert_eq!(out, brute_open(&pos, 1.3));
        // The parallel sort and search (from 0 particles) on 2 threads: the same list.
        let mut par = Vec::new();
        rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap()
            .install(|| NeighborSearch::default().find_pairs_from(&pos, None, 1.3, &mut par, 0));
        assert_eq!(par, out);
        let mut pos = a;
        pos.extend(blob(DVec3::new(91.99, 0.0, 0.0), 200));
        ns.find_pairs(&pos, Some(100.0), 1.3, &mut out);
        assert!(ns.starts.is_empty());
        let mut want = Vec::new();
        brute_force_periodic(&pos, 100.0, 1.3 * 1.3, &mut want);
        assert_eq!(out, want);
        assert!(out.iter().any(|p| p.2 != [0; 3]));
    }

    #[test]
    fn cell_search_matches_brute_force() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let pos: Vec<DVec3> = (0..400)
            .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()) * 10.0)
            .collect();
        let mut ns = NeighborSearch::default();
        let mut out = Vec::new();
        ns.find_pairs(&pos, None, 1.3, &mut out);
        assert!(!ns.starts.is_empty(), "no dense table for a dense grid");
        assert_eq!(out, brute_open(&pos, 1.3));
        ns.find_pairs(&pos, Some(10.0), 1.3, &mut out);
        let mut want = Vec::new();
        brute_force_periodic(&pos, 10.0, 1.3 * 1.3, &mut want);
        assert_eq!(out, want);
        assert!(out.iter().any(|p| p.2 != [0; 3]));
    }

    /// From `par_min` particles the search runs in parallel blocks: the same sorted list as
    /// the serial search, on 1 and 2 threads, open and periodic.
    #[test]
    fn parallel_search_matches_serial() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(8);
        let pos: Vec<DVec3> = (0..3000)
            .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()) * 30.0)
            .collect();
        for side in [None, Some(30.0)] {
            let mut want = Vec::new();
            NeighborSearch::default().find_pairs_from(&pos, side, 1.3, &mut want, usize::MAX);
            assert!(want.len() > 1000);
            assert_eq!(side.is_some(), want.iter().any(|p| p.2 != [0; 3]));
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let mut out = Vec::new();
                pool.install(|| {
                    NeighborSearch::default().find_pairs_from(&pos, side, 1.3, &mut out, 0)
                });
                assert_eq!(out, want);
            }
        }
    }
}
