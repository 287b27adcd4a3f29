//! Ballistic cluster-cluster aggregation (BCCA), docs/physics.md §4.
//!
//! Hierarchical: 2^k monomers, at every level the equal-size clusters are paired at random,
//! each pair gets independent uniformly random orientations, an isotropic approach direction
//! and an impact parameter uniform over the disk of radius R1 + R2 (R = max extent + r0,
//! docs/physics.md A10). Cluster 2 moves in a straight line until the first monomer-monomer touch
//! (hit-and-stick); misses are redrawn. Every merge makes exactly one bond, so the result has
//! N - 1 contacts.
//!
//! Bonds are placed at exactly 2 r0 (delta = 0), not at the JKR equilibrium 2 r0 - delta_0:
//! moving a freshly stuck cluster by delta_0 along the bond could bring non-bonded pairs
//! closer than 2 r0, which the engine would turn into extra contacts. The first relaxation with
//! k_n = 0.1 pulls each bond to equilibrium (each releases 0.61 F_c delta_c, a few percent of
//! E_roll, which the damping removes).

use std::collections::BTreeMap;

use glam::{DQuat, DVec3};
use jkr_contact::Material;
use rand::{seq::SliceRandom, RngExt, SeedableRng};
use rand_pcg::Pcg64;
use serde_json::json;

use crate::error::{AggregateError, Result};
use crate::format::{Aggregate, ContactRecord, GrowthLevel};
use crate::progress::{NoProgress, Progress};

/// The largest BCCA this code builds (2^24 monomers); larger requests are certainly typos.
pub const MAX_BCCA_MONOMERS: usize = 1 << 24;

/// Builds a BCCA of `monomers` (a power of two) monomers from `seed`.
///
/// The result is open (no box), at rest, centred on its centre of mass, with `N - 1` fresh
/// contacts at distance exactly 2 r0 and the growth history in `bcca_growth`.
pub fn bcca(monomers: usize, seed: u64, material: &Material) -> Result<Aggregate> {
    bcca_with_progress(monomers, seed, material, &mut NoProgress)
}

/// [`bcca`] reporting progress (one unit per merge).
pub fn bcca_with_progress(
    monomers: usize,
    seed: u64,
    material: &Material,
    progress: &mut dyn Progress,
) -> Result<Aggregate> {
    // constants(), not validate(): finite inputs whose derived values overflow are refused too.
    material.constants()?;
    if !monomers.is_power_of_two() || monomers > MAX_BCCA_MONOMERS {
        return Err(AggregateError::bad_parameter(
            "monomers",
            monomers,
            format!(
                "BCCA needs a power of two between 1 and {MAX_BCCA_MONOMERS} \
                 (nearest: {} or {})",
                monomers.max(1).next_power_of_two() / 2,
                monomers.max(1).next_power_of_two()
            ),
        ));
    }
    let r0 = material.r0_cm;
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut positions = vec![DVec3::ZERO; monomers];
    let mut clusters: Vec<Vec<u32>> = (0..monomers as u32).map(|k| vec![k]).collect();
    let mut bonds: Vec<(u32, u32)> = Vec::with_capacity(monomers.saturating_sub(1));
    let mut growth = vec![level_stats(&positions, &clusters)];
    let mut caster = RayCaster::default();
    let mut attempts_total: u64 = 0;

    progress.start("bcca", monomers.saturating_sub(1) as u64);
    while clusters.len() > 1 {
        clusters.shuffle(&mut rng);
        let mut next = Vec::with_capacity(clusters.len() / 2);
        let mut it = clusters.into_iter();
        while let (Some(a), Some(b)) = (it.next(), it.next()) {
            let (merged, bond, attempts) =
                merge_pair(&mut positions, a, b, r0, &mut rng, &mut caster);
            attempts_total += attempts;
            bonds.push(bond);
            next.push(merged);
            progress.update(bonds.len() as u64, "");
        }
        clusters = next;
        growth.push(level_stats(&positions, &clusters));
    }
    progress.finish(&format!(
        "{monomers} monomers, {} bonds, {attempts_total} shots",
        bonds.len()
    ));

    // Renumber in the order of the final member list: sub-clusters become contiguous index
    // ranges, which keeps neighbours close in memory for the engine.
    let order = clusters.pop().unwrap_or_default();
    let mut new_id = vec![0u32; monomers];
    for (k, &old) in order.iter().enumerate() {
        new_id[old as usize] = k as u32;
    }
    let com = order.iter().map(|&k| positions[k as usize]).sum::<DVec3>() / monomers as f64;
    let final_positions: Vec<DVec3> = order.iter().map(|&k| positions[k as usize] - com).collect();
    let mut contacts: Vec<ContactRecord> = bonds
        .iter()
        .map(|&(a, b)| {
            let (i, j) = {
                let (x, y) = (new_id[a as usize] as usize, new_id[b as usize] as usize);
                (x.min(y), x.max(y))
            };
            // The clusters are rigid until the engine runs, so the body-fixed pointers still
            // lie on the centre line (docs/physics.md §1.3, n_i = e, n_j = -e).
            let e = (final_positions[j] - final_positions[i]).normalize();
            ContactRecord::fresh(i, j, [0, 0, 0], e)
        })
        .collect();
    contacts.sort_by_key(|c| (c.i, c.j));

    let mut agg = Aggregate::at_rest(material.clone(), final_positions);
    agg.state.contacts = contacts;
    agg.seed = Some(seed);
    agg.bcca_growth = Some(growth);
    let mut p = BTreeMap::new();
    p.insert("monomers".into(), json!(monomers));
    p.insert("seed".into(), json!(seed));
    p.insert("rng".into(), json!("rand_pcg::Pcg64::seed_from_u64"));
    p.insert("bond_distance".into(), json!("2 r0 (delta = 0)"));
    p.insert(
        "impact_parameter".into(),
        json!("uniform over the disk of radius R1 + R2, R = max extent + r0"),
    );
    p.insert("shots".into(), json!(attempts_total));
    agg.push_provenance("bcca", p);
    Ok(agg)
}

/// Merges cluster `b` onto cluster `a`; returns the merged member list, the new bond and
/// the number of shots it took.
fn merge_pair(
    positions: &mut [DVec3],
    a: Vec<u32>,
    b: Vec<u32>,
    r0: f64,
    rng: &mut Pcg64,
    caster: &mut RayCaster,
) -> (Vec<u32>, (u32, u32), u64) {
    // docs/physics.md §4 2a: independent random orientation of each cluster about its centre.
    let body_a = oriented_about_com(positions, &a, random_rotation(rng));
    let body_b = oriented_about_com(positions, &b, random_rotation(rng));
    let bound_a = bounding_radius(&body_a) + r0;
    let bound_b = bounding_radius(&body_b) + r0;
    let disk = bound_a + bound_b;
    let mut shots = 0;
    loop {
        shots += 1;
        // 2b: isotropic direction of approach; 2c: impact parameter uniform over the disk.
        let u = random_unit_vector(rng);
        let (e1, e2) = u.any_orthonormal_pair();
        let radius = disk * rng.random::<f64>().sqrt();
        let azimuth = std::f64::consts::TAU * rng.random::<f64>();
        let b_vec = radius * (azimuth.cos() * e1 + azimuth.sin() * e2);
        // 2d: start beyond contact range and ray-cast along +u.
        let start = b_vec - (disk + 2.0 * r0) * u;
        if let Some(hit) = caster.first_contact(&body_a, &body_b, start, u, e1, e2, 2.0 * r0) {
            let offset = start + hit.travel_cm * u;
            for (k, &m) in a.iter().enumerate() {
                positions[m as usize] = body_a[k];
            }
            for (k, &m) in b.iter().enumerate() {
                positions[m as usize] = body_b[k] + offset;
            }
            let bond = (a[hit.index_a], b[hit.index_b]);
            let mut merged = a;
            merged.extend_from_slice(&b);
            return (merged, bond, shots);
        }
    }
}

/// Cluster member positions relative to the cluster's centre of mass, rotated by `q`.
fn oriented_about_com(positions: &[DVec3], members: &[u32], q: DQuat) -> Vec<DVec3> {
    let com = members
        .iter()
        .map(|&m| positions[m as usize])
        .sum::<DVec3>()
        / members.len() as f64;
    members
        .iter()
        .map(|&m| q * (positions[m as usize] - com))
        .collect()
}

fn bounding_radius(body: &[DVec3]) -> f64 {
    body.iter().map(|x| x.length()).fold(0.0, f64::max)
}

/// Uniform random rotation (Shoemake 1992, "Uniform random rotations", Graphics Gems III).
fn random_rotation(rng: &mut Pcg64) -> DQuat {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let (s1, s2) = ((1.0 - u1).sqrt(), u1.sqrt());
    DQuat::from_xyzw(
        s1 * (tau * u2).sin(),
        s1 * (tau * u2).cos(),
        s2 * (tau * u3).sin(),
        s2 * (tau * u3).cos(),
    )
    .normalize()
}

/// Isotropic unit vector (uniform cos theta and azimuth).
fn random_unit_vector(rng: &mut Pcg64) -> DVec3 {
    let z = 2.0 * rng.random::<f64>() - 1.0;
    let phi = std::f64::consts::TAU * rng.random::<f64>();
    let rho = (1.0 - z * z).max(0.0).sqrt();
    DVec3::new(rho * phi.cos(), rho * phi.sin(), z)
}

/// Radius of gyration of every cluster of one size (monomer centres about the centre of mass).
fn level_stats(positions: &[DVec3], clusters: &[Vec<u32>]) -> GrowthLevel {
    let radii: Vec<f64> = clusters
        .iter()
        .map(|c| radius_of_gyration(c.iter().map(|&m| positions[m as usize])))
        .collect();
    let n = radii.len() as f64;
    let mean = radii.iter().sum::<f64>() / n;
    let var = radii.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n;
    GrowthLevel {
        monomers_per_cluster: clusters[0].len() as u64,
        clusters: clusters.len() as u64,
        radius_of_gyration_mean_cm: mean,
        radius_of_gyration_std_cm: var.sqrt(),
    }
}

/// a_g = sqrt(<|x - X|^2>) over monomer centres.
pub(crate) fn radius_of_gyration(points: impl Iterator<Item = DVec3> + Clone) -> f64 {
    let n = points.clone().count() as f64;
    let com = points.clone().sum::<DVec3>() / n;
    (points.map(|x| (x - com).length_squared()).sum::<f64>() / n).sqrt()
}

/// The first touch of a straight-line approach.
#[derive(Debug, Clone, Copy)]
struct Hit {
    index_a: usize,
    index_b: usize,
    travel_cm: f64,
}

/// Finds the first monomer-monomer contact of cluster B moving along `u` towards cluster A.
///
/// Only pairs whose centre lines pass within the contact distance d = 2 r0 can touch, i.e.
/// pairs whose projections on the plane perpendicular to `u` are closer than d. A uniform
/// 2-D grid (cell d) of A's projection finds them by looking at 3 x 3 cells per monomer of B,
/// so a merge costs O(n_A + n_B) instead of O(n_A n_B).
#[derive(Debug, Default)]
struct RayCaster {
    cell_start: Vec<u32>,
    cell_members: Vec<u32>,
    proj_a: Vec<(f64, f64, f64)>,
}

impl RayCaster {
    #[allow(clippy::too_many_arguments)]
    fn first_contact(
        &mut self,
        body_a: &[DVec3],
        body_b: &[DVec3],
        start_b: DVec3,
        u: DVec3,
        e1: DVec3,
        e2: DVec3,
        d: f64,
    ) -> Option<Hit> {
        // Plane coordinates (p, q) and depth t along u of A.
        self.proj_a.clear();
        self.proj_a
            .extend(body_a.iter().map(|x| (x.dot(e1), x.dot(e2), x.dot(u))));
        let (mut p_min, mut q_min) = (f64::INFINITY, f64::INFINITY);
        let (mut p_max, mut q_max) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        for &(p, q, _) in &self.proj_a {
            p_min = p_min.min(p);
            p_max = p_max.max(p);
            q_min = q_min.min(q);
            q_max = q_max.max(q);
        }
        let nx = ((p_max - p_min) / d) as usize + 1;
        let ny = ((q_max - q_min) / d) as usize + 1;
        let cell_of = |p: f64, q: f64| -> (usize, usize) {
            (((p - p_min) / d) as usize, ((q - q_min) / d) as usize)
        };
        // Counting sort of A into cells (CSR layout).
        self.cell_start.clear();
        self.cell_start.resize(nx * ny + 1, 0);
        for &(p, q, _) in &self.proj_a {
            let (cx, cy) = cell_of(p, q);
            self.cell_start[cy * nx + cx + 1] += 1;
        }
        for c in 0..nx * ny {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_members.clear();
        self.cell_members.resize(body_a.len(), 0);
        let mut fill = self.cell_start.clone();
        for (k, &(p, q, _)) in self.proj_a.iter().enumerate() {
            let (cx, cy) = cell_of(p, q);
            let slot = &mut fill[cy * nx + cx];
            self.cell_members[*slot as usize] = k as u32;
            *slot += 1;
        }

        let (bp0, bq0, bt0) = (start_b.dot(e1), start_b.dot(e2), start_b.dot(u));
        let d2 = d * d;
        let mut best: Option<Hit> = None;
        for (jb, y) in body_b.iter().enumerate() {
            let (pb, qb, tb) = (y.dot(e1) + bp0, y.dot(e2) + bq0, y.dot(u) + bt0);
            // Cells within distance d of (pb, qb), clipped to A's grid.
            let fx = (pb - p_min) / d;
            let fy = (qb - q_min) / d;
            if fx < -1.0 || fy < -1.0 || fx >= nx as f64 + 1.0 || fy >= ny as f64 + 1.0 {
                continue;
            }
            let cx = fx.floor() as i64;
            let cy = fy.floor() as i64;
            for gy in (cy - 1).max(0)..=(cy + 1).min(ny as i64 - 1) {
                for gx in (cx - 1).max(0)..=(cx + 1).min(nx as i64 - 1) {
                    let c = gy as usize * nx + gx as usize;
                    let range = self.cell_start[c] as usize..self.cell_start[c + 1] as usize;
                    for &ia in &self.cell_members[range] {
                        let (pa, qa, ta) = self.proj_a[ia as usize];
                        let perp2 = (pb - pa).powi(2) + (qb - qa).powi(2);
                        if perp2 >= d2 {
                            continue;
                        }
                        // |p + s u| = d with p = y_b - x_a: first (smaller) root.
                        let travel = (ta - tb) - (d2 - perp2).sqrt();
                        if best.is_none_or(|h| travel < h.travel_cm) {
                            best = Some(Hit {
                                index_a: ia as usize,
                                index_b: jb,
                                travel_cm: travel,
                            });
                        }
                    }
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute-force check of the grid ray cast against all pairs.
    #[test]
    fn ray_cast_matches_brute_force() {
        let mut rng = Pcg64::seed_from_u64(3);
        let r0 = 1.0;
        let a: Vec<DVec3> = (0..300)
            .map(|_| random_unit_vector(&mut rng) * 20.0 * rng.random::<f64>())
            .collect();
        let b: Vec<DVec3> = (0..200)
            .map(|_| random_unit_vector(&mut rng) * 15.0 * rng.random::<f64>())
            .collect();
        let mut caster = RayCaster::default();
        let mut hits = 0;
        for _ in 0..200 {
            let u = random_unit_vector(&mut rng);
            let (e1, e2) = u.any_orthonormal_pair();
            let start = (rng.random::<f64>() * 30.0) * e1 + 5.0 * e2 - 80.0 * u;
            let fast = caster.first_contact(&a, &b, start, u, e1, e2, 2.0 * r0);
            let mut slow: Option<(usize, usize, f64)> = None;
            for (ia, xa) in a.iter().enumerate() {
                for (ib, yb) in b.iter().enumerate() {
                    let p = *yb + start - *xa;
                    let pu = p.dot(u);
                    let disc = pu * pu - p.length_squared() + 4.0 * r0 * r0;
                    if disc > 0.0 {
                        let s = -pu - disc.sqrt();
                        if slow.is_none_or(|h| s < h.2) {
                            slow = Some((ia, ib, s));
                        }
                    }
                }
            }
            match (fast, slow) {
                (None, None) => {}
                (Some(h), Some(s)) => {
                    hits += 1;
                    assert_eq!((h.index_a, h.index_b), (s.0, s.1));
                    assert!((h.travel_cm - s.2).abs() < 1e-9);
                }
                other => panic!("grid and brute force disagree: {other:?}"),
            }
        }
        assert!(hits > 20, "the test should exercise hits ({hits})");
    }

    #[test]
    fn random_rotation_is_unit_and_isotropic() {
        let mut rng = Pcg64::seed_from_u64(11);
        let n = 20000;
        let mut mean = DVec3::ZERO;
        for _ in 0..n {
            let q = random_rotation(&mut rng);
            assert!((q.length() - 1.0).abs() < 1e-12);
            mean += q * DVec3::X;
        }
        // A uniform rotation maps a fixed vector to a uniform direction: mean ~ 0 +- 1/sqrt(3n).
        assert!((mean / n as f64).length() < 5.0 / (3.0 * n as f64).sqrt());
    }

    #[test]
    fn non_power_of_two_is_rejected_with_neighbours() {
        let err = bcca(1000, 1, &Material::ice()).unwrap_err().to_string();
        assert!(
            err.contains("power of two") && err.contains("512 or 1024"),
            "{err}"
        );
        assert!(bcca(0, 1, &Material::ice()).is_err());
    }

    #[test]
    fn same_seed_same_aggregate() {
        let a = bcca(64, 42, &Material::ice()).unwrap();
        let b = bcca(64, 42, &Material::ice()).unwrap();
        let c = bcca(64, 43, &Material::ice()).unwrap();
        assert_eq!(a, b);
        assert_ne!(a.state.positions_cm, c.state.positions_cm);
    }

    #[test]
    fn single_monomer_is_trivial() {
        let a = bcca(1, 0, &Material::ice()).unwrap();
        assert_eq!(a.monomers(), 1);
        assert!(a.state.contacts.is_empty());
    }
}
