//! Seeded synthetic aggregates for tests, benchmarks and the `collision-sim test-pebble`
//! command: a random particle-cluster walk ([`random_aggregate`]), a periodic lattice gas
//! ([`lattice_gas`]), a compact sequential pebble ([`compact_pebble`]) and a near-spherical
//! FCC lattice pebble ([`lattice_pebble`]).
//! Their RNG sequences are fixed: the same arguments give bit-identical aggregates.

use std::collections::HashMap;

use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

use crate::contact_graph::DisjointSets;
use crate::engine::{ContactRecord, EngineError, State};
use crate::Material;

/// A seeded random particle-cluster aggregate: each new monomer is attached at the equilibrium
/// distance 2 r0 - delta_0 to a parent, mostly the previous monomer (a random walk) and with
/// probability `branch_probability` a random earlier one (branches). Candidates overlapping any
/// other monomer deeper than delta = 0 are redrawn, so the contact graph is a tree plus a few
/// accidental touches. Monomers get random velocities of rms `v_rms_cm_s` per component.
pub fn random_aggregate(
    material: &Material,
    n: usize,
    seed: u64,
    branch_probability: f64,
    v_rms_cm_s: f64,
) -> Result<(Vec<DVec3>, Vec<DVec3>), EngineError> {
    let c = material.constants()?;
    let mut rng = Pcg64::seed_from_u64(seed);
    let bond = 2.0 * c.r0_cm - c.delta_0_cm;
    let cell = 2.0 * c.r0_cm;
    let key = |p: DVec3| {
        let q = (p / cell).floor();
        (q.x as i64, q.y as i64, q.z as i64)
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    let mut pos: Vec<DVec3> = Vec::with_capacity(n);
    if n > 0 {
        pos.push(DVec3::ZERO);
        grid.entry(key(DVec3::ZERO)).or_default().push(0);
    }
    while pos.len() < n {
        let parent = if rng.random::<f64>() < branch_probability {
            rng.random_range(0..pos.len())
        } else {
            pos.len() - 1
        };
        for _ in 0..64 {
            let z: f64 = rng.random_range(-1.0..1.0);
            let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let s = (1.0 - z * z).sqrt();
            let cand = pos[parent] + bond * DVec3::new(s * phi.cos(), s * phi.sin(), z);
            let (kx, ky, kz) = key(cand);
            let mut ok = true;
            'search: for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(list) = grid.get(&(kx + dx, ky + dy, kz + dz)) {
                            for &m in list {
                                if m != parent && (pos[m] - cand).length() < 2.0 * c.r0_cm {
                                    ok = false;
                                    break 'search;
                                }
                            }
                        }
                    }
                }
            }
            if ok {
                grid.entry(key(cand)).or_default().push(pos.len());
                pos.push(cand);
                break;
            }
        }
    }
    let vel = (0..n)
        .map(|_| {
            let g = |rng: &mut Pcg64| {
                // Sum of 3 uniforms: roughly normal, unit variance.
                (rng.random::<f64>() + rng.random::<f64>() + rng.random::<f64>() - 1.5) * 2.0
            };
            DVec3::new(g(&mut rng), g(&mut rng), g(&mut rng)) * v_rms_cm_s
        })
        .collect();
    Ok((pos, vel))
}

/// A jittered simple-cubic gas of `cells_per_side`^3 monomers (spacing 2.05 r0, each moved by
/// up to 0.02 r0 per axis) with random velocities of up to `v_cm_s` per component, for a
/// periodic box of the returned side `cells_per_side * 2.05 r0` (cm): many wraps and contacts
/// through the faces. Returns positions (cm), velocities (cm/s) and the side.
pub fn lattice_gas(
    material: &Material,
    cells_per_side: usize,
    seed: u64,
    v_cm_s: f64,
) -> Result<(Vec<DVec3>, Vec<DVec3>, f64), EngineError> {
    let c = material.constants()?;
    let k = cells_per_side;
    let a = 2.05 * c.r0_cm;
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut pos = Vec::with_capacity(k * k * k);
    let mut vel = Vec::with_capacity(k * k * k);
    let mut u = || rng.random_range(-1.0..1.0);
    for i in 0..k {
        for j in 0..k {
            for l in 0..k {
                let jit = DVec3::new(u(), u(), u()) * 0.02 * c.r0_cm;
                pos.push((DVec3::new(i as f64, j as f64, l as f64) + 0.5) * a + jit);
                vel.push(DVec3::new(u(), u(), u()) * v_cm_s);
            }
        }
    }
    Ok((pos, vel, k as f64 * a))
}

/// A compact random pebble built by sequential random contact: each new monomer touches a
/// random existing one (biased to the centre) in a random direction, at the JKR equilibrium
/// spacing, and is kept only if it is clear of every other monomer. Contacts are fresh
/// records, so the pebble is one connected tree (test pebbles only). Ice monomers, at rest.
pub fn compact_pebble(n: usize, seed: u64) -> State {
    let m = Material::ice();
    let r0 = m.r0_cm;
    let delta0 = ice_delta_0_cm();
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
    State {
        contacts,
        ..State::at_rest(pos)
    }
}

/// A near-spherical test pebble: the sites of an FCC lattice with nearest-neighbour spacing
/// 2 r0 - delta_0 (JKR equilibrium, so it starts at rest) inside a sphere of `radius_r0` r0,
/// each kept with probability `keep` (filling factor ~ 0.74 keep; above the FCC site
/// percolation threshold 0.198 the kept sites form one giant cluster), every nearest-neighbour
/// pair a fresh contact, and only the largest connected component kept (none when no site
/// is kept). Ice monomers, at rest.
pub fn lattice_pebble(radius_r0: f64, keep: f64, seed: u64) -> State {
    let m = Material::ice();
    let r0 = m.r0_cm;
    let d = 2.0 * r0 - ice_delta_0_cm();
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
    let mut ds = DisjointSets::new(sites.len());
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
        .map(|(&r, _)| r);
    let Some(best) = best else {
        return State::default();
    };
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
    State {
        contacts,
        ..State::at_rest(pos)
    }
}

/// delta_0 of ice (cm): the equilibrium compression the test pebbles are built at.
fn ice_delta_0_cm() -> f64 {
    // The built-in ice material is valid, so its constants exist; NaN would only make the
    // pebble empty, never panic.
    Material::ice()
        .constants()
        .map_or(f64::NAN, |c| c.delta_0_cm)
}
