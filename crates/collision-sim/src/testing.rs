//! Test helpers shared by the unit tests, the integration tests and the sweep's smoke tests.
//! Not part of the stable API.

use std::collections::HashMap;

use aggregate_gen::{Aggregate, ContactRecord};
use glam::DVec3;
use jkr_contact::Material;
use rand::RngExt;
use rand_pcg::Pcg64;

/// A compact random pebble built by sequential random contact: each new monomer touches a
/// random existing one (biased to the centre) in a random direction, at the JKR equilibrium
/// spacing, and is kept only if it is clear of every other monomer. Contacts are fresh
/// records, so the pebble is one connected tree (test pebbles only).
pub fn compact_pebble(n: usize, seed: u64) -> Aggregate {
    let m = Material::ice();
    let r0 = m.r0_cm;
    let delta0 = m.constants().unwrap().delta_0_cm;
    let mut rng = Pcg64::new(seed as u128, 0xc011_1510);
    let mut pos = vec![DVec3::ZERO];
    let mut contacts = Vec::new();
    // Hash grid of cell 2.02 r0: every monomer closer than that lies in the 27 cells around.
    let cell = 2.02 * r0;
    let cell_of = |x: DVec3| {
        (
            (x.x / cell).floor() as i64,
            (x.y / cell).floor() as i64,
            (x.z / cell).floor() as i64,
        )
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    grid.entry(cell_of(DVec3::ZERO)).or_default().push(0);
    while pos.len() < n {
        let k = rng.random_range(0..pos.len());
        // Prefer monomers near the centre, so the cluster stays compact.
        let k2 = rng.random_range(0..pos.len());
        let k = if pos[k2].length() < pos[k].length() {
            k2
        } else {
            k
        };
        let dir = loop {
            let v = DVec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - DVec3::ONE;
            let l = v.length();
            if l > 1e-3 && l <= 1.0 {
                break v / l;
            }
        };
        // Equilibrium spacing 2 r0 - delta_0, so the test pebble starts near rest.
        let x = pos[k] + (2.0 * r0 - delta0) * dir;
        let key = cell_of(x);
        let clear = (-1..=1).all(|dx| {
            (-1..=1).all(|dy| {
                (-1..=1).all(|dz| {
                    grid.get(&(key.0 + dx, key.1 + dy, key.2 + dz))
                        .is_none_or(|list| {
                            list.iter()
                                .all(|&q| q == k || pos[q].distance(x) >= 2.0 * r0 * 1.01)
                        })
                })
            })
        });
        if !clear {
            continue;
        }
        let j = pos.len();
        contacts.push(ContactRecord::fresh(k, j, [0, 0, 0], dir));
        grid.entry(key).or_default().push(j);
        pos.push(x);
    }
    let mut agg = Aggregate::at_rest(m, pos);
    agg.contacts = contacts;
    agg
}

/// A near-spherical test pebble: the sites of an FCC lattice with nearest-neighbour spacing
/// 2 r0 - delta_0 (JKR equilibrium, so it starts at rest) inside a sphere of `radius_r0` r0,
/// each kept with probability `keep` (filling factor ~ 0.74 keep; above the FCC site
/// percolation threshold 0.198 the kept sites form one giant cluster), every nearest-neighbour
/// pair a fresh contact, and only the largest connected component kept.
pub fn lattice_pebble(radius_r0: f64, keep: f64, seed: u64) -> Aggregate {
    let m = Material::ice();
    let r0 = m.r0_cm;
    let d = 2.0 * r0 - m.constants().unwrap().delta_0_cm;
    let a = d * std::f64::consts::SQRT_2; // cubic cell side
    let radius = radius_r0 * r0;
    let kmax = (radius / a).ceil() as i64 + 1;
    let basis = [
        DVec3::ZERO,
        DVec3::new(0.5, 0.5, 0.0),
        DVec3::new(0.5, 0.0, 0.5),
        DVec3::new(0.0, 0.5, 0.5),
    ];
    let mut rng = Pcg64::new(seed as u128, 0x01a7_71ce);
    let mut sites = Vec::new();
    for ix in -kmax..=kmax {
        for iy in -kmax..=kmax {
            for iz in -kmax..=kmax {
                for b in basis {
                    let x = (DVec3::new(ix as f64, iy as f64, iz as f64) + b) * a;
                    // Draw for every site so the pattern does not depend on the radius cut.
                    let u: f64 = rng.random();
                    if x.length() <= radius && u < keep {
                        sites.push(x);
                    }
                }
            }
        }
    }
    // Nearest-neighbour pairs via a hash grid of cell d.
    let key = |x: DVec3| {
        (
            (x.x / d).floor() as i64,
            (x.y / d).floor() as i64,
            (x.z / d).floor() as i64,
        )
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    for (k, &x) in sites.iter().enumerate() {
        grid.entry(key(x)).or_default().push(k);
    }
    let mut pairs = Vec::new();
    for (i, &x) in sites.iter().enumerate() {
        let c = key(x);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&(c.0 + dx, c.1 + dy, c.2 + dz)) {
                        for &j in list {
                            if j > i && sites[j].distance(x) < 1.01 * d {
                                pairs.push((i, j));
                            }
                        }
                    }
                }
            }
        }
    }
    // Largest component only.
    let mut ds = crate::outcome::DisjointSets::new(sites.len());
    for &(i, j) in &pairs {
        ds.union(i as u32, j as u32);
    }
    let roots: Vec<u32> = (0..sites.len() as u32).map(|k| ds.find(k)).collect();
    let mut count: HashMap<u32, usize> = HashMap::new();
    for &r in &roots {
        *count.entry(r).or_default() += 1;
    }
    let best = count
        .iter()
        .max_by_key(|&(&r, &c)| (c, std::cmp::Reverse(r)))
        .map(|(&r, _)| r)
        .expect("at least one site");
    let mut new_index = vec![usize::MAX; sites.len()];
    let mut pos = Vec::new();
    for (k, &x) in sites.iter().enumerate() {
        if roots[k] == best {
            new_index[k] = pos.len();
            pos.push(x);
        }
    }
    let contacts = pairs
        .iter()
        .filter(|&&(i, _)| roots[i] == best)
        .map(|&(i, j)| {
            let (ni, nj) = (new_index[i], new_index[j]);
            ContactRecord::fresh(ni, nj, [0, 0, 0], (pos[nj] - pos[ni]).normalize())
        })
        .collect();
    let mut agg = Aggregate::at_rest(m, pos);
    agg.contacts = contacts;
    agg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_pebble_is_one_round_body() {
        let p = lattice_pebble(8.0, 0.4, 1);
        crate::scene::check_pebble(&p, "lattice").unwrap();
        let n = p.monomers();
        // ~ 0.74 * 0.4 * 8^3 = 152 monomers; r_p close to the carving radius.
        assert!((100..200).contains(&n), "{n}");
        let rp = crate::measure::pebble_radius_cm(&p.positions_cm) / p.material.r0_cm;
        assert!((6.0..9.0).contains(&rp), "r_p = {rp} r0");
        let coord = 2.0 * p.contacts.len() as f64 / n as f64;
        assert!((3.0..6.0).contains(&coord), "coordination {coord}");
    }
}
