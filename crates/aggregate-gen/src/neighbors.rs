//! Close pairs of monomers (cell list), open or periodic with minimum images.

use std::collections::HashMap;

use glam::DVec3;

/// A pair closer than the cut-off: `i < j`, the partner sits at `x_j + shift * L`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ClosePair {
    pub i: usize,
    pub j: usize,
    pub shift: [i32; 3],
    pub distance_cm: f64,
}

/// Every pair with centre distance `<= cutoff_cm` (minimum image when `box_side_cm` is given,
/// which requires `cutoff_cm < box_side_cm / 2`). Sorted by `(i, j)`.
pub(crate) fn close_pairs(
    positions: &[DVec3],
    box_side_cm: Option<f64>,
    cutoff_cm: f64,
) -> Vec<ClosePair> {
    let mut out = Vec::new();
    let cell = cutoff_cm;
    match box_side_cm {
        None => {
            let key = |x: DVec3| {
                let c = (x / cell).floor();
                (c.x as i64, c.y as i64, c.z as i64)
            };
            let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
            for (k, &x) in positions.iter().enumerate() {
                grid.entry(key(x)).or_default().push(k);
            }
            for (i, &xi) in positions.iter().enumerate() {
                let (cx, cy, cz) = key(xi);
                for dz in -1..=1 {
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            let Some(members) = grid.get(&(cx + dx, cy + dy, cz + dz)) else {
                                continue;
                            };
                            for &j in members {
                                if j <= i {
                                    continue;
                                }
                                let d = (positions[j] - xi).length();
                                if d <= cutoff_cm {
                                    out.push(ClosePair {
                                        i,
                                        j,
                                        shift: [0, 0, 0],
                                        distance_cm: d,
                                    });
                                }
                            }
                        }
                    }
                }
            }
        }
        Some(l) => {
            assert!(
                cutoff_cm < 0.5 * l,
                "cut-off must be below half the box side"
            );
            let ncell = ((l / cell).floor() as i64).max(1);
            if ncell < 3 {
                // Too few cells for a 3x3x3 stencil without double counting: brute force.
                for i in 0..positions.len() {
                    for j in i + 1..positions.len() {
                        let (shift, d) = min_image(positions[i], positions[j], l);
                        if d <= cutoff_cm {
                            out.push(ClosePair {
                                i,
                                j,
                                shift,
                                distance_cm: d,
                            });
                        }
                    }
                }
            } else {
                let side = l / ncell as f64;
                let key = |x: DVec3| {
                    let c = (x / side).floor();
                    (
                        (c.x as i64).rem_euclid(ncell),
                        (c.y as i64).rem_euclid(ncell),
                        (c.z as i64).rem_euclid(ncell),
                    )
                };
                let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
                for (k, &x) in positions.iter().enumerate() {
                    grid.entry(key(x)).or_default().push(k);
                }
                for (i, &xi) in positions.iter().enumerate() {
                    let (cx, cy, cz) = key(xi);
                    for dz in -1..=1 {
                        for dy in -1..=1 {
                            for dx in -1..=1 {
                                let c = (
                                    (cx + dx).rem_euclid(ncell),
                                    (cy + dy).rem_euclid(ncell),
                                    (cz + dz).rem_euclid(ncell),
                                );
                                let Some(members) = grid.get(&c) else {
                                    continue;
                                };
                                for &j in members {
                                    if j <= i {
                                        continue;
                                    }
                                    let (shift, d) = min_image(xi, positions[j], l);
                                    if d <= cutoff_cm {
                                        out.push(ClosePair {
                                            i,
                                            j,
                                            shift,
                                            distance_cm: d,
                                        });
                                    }
                                }
                            }
                        }
                    }
                }
                // With ncell == 3 the stencil wraps onto itself and can visit a cell twice.
                out.sort_by_key(|p| (p.i, p.j, p.shift));
                out.dedup_by_key(|p| (p.i, p.j, p.shift));
            }
        }
    }
    out.sort_by_key(|p| (p.i, p.j, p.shift));
    out
}

/// The image shift `s` of `xj` nearest to `xi` (partner at `xj + s L`) and that distance.
pub(crate) fn min_image(xi: DVec3, xj: DVec3, l: f64) -> ([i32; 3], f64) {
    let d = xj - xi;
    let s = -(d / l).round();
    let shift = [s.x as i32, s.y as i32, s.z as i32];
    (shift, (d + s * l).length())
}

/// Fresh contacts (pointers on the centre line, no twist) for every pair with centre distance
/// `<= 2 r0 (1 + tolerance)`: what the engine would create for touching pairs (delta >= 0),
/// optionally widened for inputs written with limited precision.
pub(crate) fn touching_contacts(
    positions: &[DVec3],
    box_side_cm: Option<f64>,
    r0_cm: f64,
    tolerance: f64,
) -> Vec<crate::format::ContactRecord> {
    let cutoff = 2.0 * r0_cm * (1.0 + tolerance);
    close_pairs(positions, box_side_cm, cutoff)
        .into_iter()
        .map(|p| {
            let s = glam::DVec3::new(p.shift[0] as f64, p.shift[1] as f64, p.shift[2] as f64);
            let partner = positions[p.j] + s * box_side_cm.unwrap_or(0.0);
            let e = (partner - positions[p.i]).normalize();
            crate::format::ContactRecord::fresh(p.i, p.j, p.shift, e)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn brute(positions: &[DVec3], l: Option<f64>, cut: f64) -> Vec<(usize, usize, [i32; 3])> {
        let mut v = Vec::new();
        for i in 0..positions.len() {
            for j in i + 1..positions.len() {
                let (s, d) = match l {
                    Some(l) => min_image(positions[i], positions[j], l),
                    None => ([0, 0, 0], (positions[j] - positions[i]).length()),
                };
                if d <= cut {
                    v.push((i, j, s));
                }
            }
        }
        v
    }

    #[test]
    fn cell_list_matches_brute_force() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        for (l, cut) in [(10.0, 1.0), (10.0, 3.2), (10.0, 4.9)] {
            let pos: Vec<DVec3> = (0..400)
                .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()) * l)
                .collect();
            for bx in [None, Some(l)] {
                let fast: Vec<_> = close_pairs(&pos, bx, cut)
                    .iter()
                    .map(|p| (p.i, p.j, p.shift))
                    .collect();
                assert_eq!(fast, brute(&pos, bx, cut), "box {bx:?} cut {cut}");
            }
        }
    }
}
