//! The collision scene (paper Sect. 2.2, docs/physics.md §5.4 "Collisions"): two pebbles, the
//! second
//! given a seeded uniform random rotation, both centred on the x-axis just out of contact and
//! moving towards each other with relative speed v0 (each ±v0/2 for identical pebbles). The
//! contacts inside each pebble come from its file with their full history; none cross.

use std::collections::HashMap;

use aggregate_gen::{Aggregate, ContactRecord};
use glam::{DQuat, DVec3};
use jkr_contact::engine::{State, StateFile};
use jkr_contact::Material;
use rand::RngExt;

use crate::error::CollisionError;
use crate::measure::{centroid, Label, PEBBLE_A, PEBBLE_B};
use jkr_contact::contact_graph::DisjointSets;

/// A uniformly distributed random rotation (Shoemake 1992, "Uniform random rotations",
/// Graphics Gems III): three uniforms give a unit quaternion uniform on S^3.
pub fn random_rotation<R: rand::Rng + ?Sized>(rng: &mut R) -> DQuat {
    let u1: f64 = rng.random();
    let u2: f64 = rng.random();
    let u3: f64 = rng.random();
    let (s1, s2) = ((1.0 - u1).sqrt(), u1.sqrt());
    let (t2, t3) = (std::f64::consts::TAU * u2, std::f64::consts::TAU * u3);
    DQuat::from_xyzw(s1 * t2.sin(), s1 * t2.cos(), s2 * t3.sin(), s2 * t3.cos()).normalize()
}

/// The two-pebble initial state handed to the engine.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The common material.
    pub material: Material,
    /// The engine state in open space: pebble A's monomers first (indices `0..n_a`), then
    /// pebble B's; the contacts inside each pebble with their history (B's indices offset by
    /// `n_a`, pointers rotated).
    pub state: State,
    /// Pebble label of every monomer.
    pub labels: Vec<Label>,
    /// Number of monomers in pebble A.
    pub n_a: usize,
    /// The rotation applied to pebble B.
    pub rotation: DQuat,
    /// Distance between the two pebble centroids along x at the start (cm).
    pub centre_separation_cm: f64,
    /// Smallest surface-to-surface gap between monomers of different pebbles at the start (cm).
    pub gap_cm: f64,
}

/// Checks that a pebble is usable in an open-boundary collision: non-empty, no periodic
/// contacts, and one connected body (a single component of its contact graph).
pub(crate) fn check_pebble(p: &Aggregate, which: &str) -> Result<(), CollisionError> {
    p.validate()
        .map_err(|e| CollisionError::BadPebble(format!("{which}: {e}")))?;
    let n = p.monomers();
    if n < 2 {
        return Err(CollisionError::BadPebble(format!(
            "{which}: {n} monomer(s); a pebble needs at least 2"
        )));
    }
    if let Some(c) = p.state.contacts.iter().find(|c| c.shift != [0, 0, 0]) {
        return Err(CollisionError::BadPebble(format!(
            "{which}: contact {}-{} crosses a periodic boundary (shift {:?}); carve an open \
             pebble first",
            c.i, c.j, c.shift
        )));
    }
    let mut ds = DisjointSets::new(n);
    for c in &p.state.contacts {
        ds.union(c.i as u32, c.j as u32);
    }
    let root = ds.find(0);
    let in_main = (0..n as u32).filter(|&k| ds.find(k) == root).count();
    let mut roots: Vec<u32> = (0..n as u32).map(|k| ds.find(k)).collect();
    roots.sort_unstable();
    roots.dedup();
    if roots.len() != 1 {
        return Err(CollisionError::BadPebble(format!(
            "{which}: not one connected body: its contact graph has {} components \
             (monomer 0's holds {in_main} of {n} monomers); remove the loose parts first",
            roots.len()
        )));
    }
    Ok(())
}

impl Scene {
    /// Builds the scene from pebble `a` (kept as is) and pebble `b` (rotated by `rotation`),
    /// relative speed `v0_cm_s` along x, closest monomers of different pebbles `gap_cm` apart
    /// (surface to surface). The centre of mass is at the origin and at rest.
    pub fn build(
        a: &Aggregate,
        b: &Aggregate,
        rotation: DQuat,
        v0_cm_s: f64,
        gap_cm: f64,
    ) -> Result<Self, CollisionError> {
        if a.material != b.material {
            return Err(CollisionError::MaterialMismatch {
                a: a.material.name.clone(),
                b: b.material.name.clone(),
            });
        }
        let r0 = a.material.r0_cm;
        let (n_a, n_b) = (a.monomers(), b.monomers());
        let ca = centroid(&a.state.positions_cm);
        let cb = centroid(&b.state.positions_cm);
        let pa: Vec<DVec3> = a.state.positions_cm.iter().map(|&x| x - ca).collect();
        let pb: Vec<DVec3> = b
            .state
            .positions_cm
            .iter()
            .map(|&x| rotation * (x - cb))
            .collect();
        let d_touch = 2.0 * r0 + gap_cm;
        let s = approach_distance(&pa, &pb, d_touch);
        // Centroids on the x-axis with the centre of mass (equal monomer masses) at the origin.
        let n_tot = (n_a + n_b) as f64;
        let xa = -s * n_b as f64 / n_tot;
        let xb = s * n_a as f64 / n_tot;
        // Relative speed v0 with zero total momentum (±v0/2 for identical pebbles).
        let va = v0_cm_s * n_b as f64 / n_tot;
        let vb = -v0_cm_s * n_a as f64 / n_tot;
        let vca = centroid(&a.state.velocities_cm_s);
        let vcb = centroid(&b.state.velocities_cm_s);

        let mut positions = Vec::with_capacity(n_a + n_b);
        positions.extend(pa.iter().map(|&x| x + DVec3::X * xa));
        positions.extend(pb.iter().map(|&x| x + DVec3::X * xb));
        let mut velocities = Vec::with_capacity(n_a + n_b);
        velocities.extend(
            a.state
                .velocities_cm_s
                .iter()
                .map(|&v| v - vca + DVec3::X * va),
        );
        velocities.extend(
            b.state
                .velocities_cm_s
                .iter()
                .map(|&v| rotation * (v - vcb) + DVec3::X * vb),
        );
        let mut omegas = a.state.angular_velocities_rad_s.clone();
        omegas.extend(
            b.state
                .angular_velocities_rad_s
                .iter()
                .map(|&w| rotation * w),
        );
        let mut contacts = a.state.contacts.clone();
        contacts.extend(b.state.contacts.iter().map(|c| ContactRecord {
            i: c.i + n_a,
            j: c.j + n_a,
            n_i: (rotation * c.n_i).normalize(),
            n_j: (rotation * c.n_j).normalize(),
            ..*c
        }));
        let mut labels = vec![PEBBLE_A; n_a];
        labels.resize(n_a + n_b, PEBBLE_B);
        let gap = min_cross_distance(&positions[..n_a], &positions[n_a..]) - 2.0 * r0;
        Ok(Self {
            material: a.material.clone(),
            state: State {
                positions_cm: positions,
                velocities_cm_s: velocities,
                angular_velocities_rad_s: omegas,
                contacts,
            },
            labels,
            n_a,
            rotation,
            centre_separation_cm: s,
            gap_cm: gap,
        })
    }

    /// The scene as an engine state file (open space): what `collision-sim run --write-scene`
    /// writes and `jkr-contact bench --state` and `compare --state` read.
    pub fn state_file(&self) -> StateFile {
        StateFile {
            material: self.material.clone(),
            state: self.state.clone(),
            box_side_cm: None,
        }
    }
}

/// Bins points by their (y, z) cell of side `cell`.
fn yz_grid(points: &[DVec3], cell: f64) -> HashMap<(i64, i64), Vec<usize>> {
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (k, p) in points.iter().enumerate() {
        let key = ((p.y / cell).floor() as i64, (p.z / cell).floor() as i64);
        grid.entry(key).or_default().push(k);
    }
    grid
}

/// The smallest centre distance s along +x such that, with `b` shifted by s x̂, no point of `b`
/// is closer than `d` to a point of `a`: max over pairs with transverse distance rho < d of
/// (x_a - x_b) + sqrt(d^2 - rho^2). Uses a y-z grid, so the cost is ~N times a column.
pub(crate) fn approach_distance(a: &[DVec3], b: &[DVec3], d: f64) -> f64 {
    let grid = yz_grid(a, d);
    let mut s = f64::NEG_INFINITY;
    for q in b {
        let (cy, cz) = ((q.y / d).floor() as i64, (q.z / d).floor() as i64);
        for dy in -1..=1 {
            for dz in -1..=1 {
                let Some(list) = grid.get(&(cy + dy, cz + dz)) else {
                    continue;
                };
                for &k in list {
                    let p = a[k];
                    let rho2 = (p.y - q.y).powi(2) + (p.z - q.z).powi(2);
                    if rho2 < d * d {
                        s = s.max(p.x - q.x + (d * d - rho2).sqrt());
                    }
                }
            }
        }
    }
    if s.is_finite() {
        s
    } else {
        // No overlapping columns at all (cannot happen for real pebbles): just touch bounding boxes.
        let max_a = a.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
        let min_b = b.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
        max_a - min_b + d
    }
}

/// Smallest distance between a point of `a` and a point of `b` (grid on all three axes).
pub(crate) fn min_cross_distance(a: &[DVec3], b: &[DVec3]) -> f64 {
    // Any cell size works; the monomer diameter scale keeps the lists short.
    let span = a
        .iter()
        .chain(b)
        .fold(0.0f64, |m, p| m.max(p.abs().max_element()))
        .max(f64::MIN_POSITIVE);
    let cell = span / 16.0;
    let key = |p: &DVec3| {
        (
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        )
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    for (k, p) in a.iter().enumerate() {
        grid.entry(key(p)).or_default().push(k);
    }
    // Shell r around q's cell: every point of `a` in it, best distance so far.
    let shell = |q: &DVec3, r: i64, best: &mut f64| {
        let (x, y, z) = key(q);
        for dx in -r..=r {
            for dy in -r..=r {
                for dz in -r..=r {
                    if dx.abs().max(dy.abs()).max(dz.abs()) != r {
                        continue;
                    }
                    if let Some(list) = grid.get(&(x + dx, y + dy, z + dz)) {
                        for &k in list {
                            *best = best.min(a[k].distance(*q));
                        }
                    }
                }
            }
        }
    };
    // First the 27 cells around every point: pebbles placed for a collision touch, so this
    // usually finds the minimum (any pair closer than one cell is in them) and bounds the
    // shell search below; in `b`'s order alone the first points would search far shells.
    let mut best = f64::INFINITY;
    for q in b {
        shell(q, 0, &mut best);
        shell(q, 1, &mut best);
    }
    if best <= cell {
        return best;
    }
    for q in b {
        // Search growing shells until the best distance is certainly found.
        let mut r = 0i64;
        loop {
            shell(q, r, &mut best);
            if (r as f64) * cell >= best || r > 64 {
                break;
            }
            r += 1;
        }
    }
    best
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use rand_pcg::Pcg64;

    /// [`jkr_contact::synthetic::compact_pebble`] as an open ice aggregate.
    pub(crate) fn compact_pebble(n: usize, seed: u64) -> Aggregate {
        let state = jkr_contact::synthetic::compact_pebble(n, seed);
        Aggregate::from_state(Material::ice(), state, None)
    }

    #[test]
    fn lattice_pebble_is_one_round_body() {
        let state = jkr_contact::synthetic::lattice_pebble(8.0, 0.4, 1);
        let p = Aggregate::from_state(Material::ice(), state, None);
        check_pebble(&p, "lattice").unwrap();
        let n = p.monomers();
        // ~ 0.74 * 0.4 * 8^3 = 152 monomers; r_p close to the carving radius.
        assert!((100..200).contains(&n), "{n}");
        let rp = crate::measure::pebble_radius_cm(&p.state.positions_cm) / p.material.r0_cm;
        assert!((6.0..9.0).contains(&rp), "r_p = {rp} r0");
        let coord = 2.0 * p.state.contacts.len() as f64 / n as f64;
        assert!((3.0..6.0).contains(&coord), "coordination {coord}");
    }

    #[test]
    fn rotation_is_uniform_in_its_moments() {
        // For a uniform rotation, the rotated x-axis is uniform on the sphere: <n> = 0 and
        // <n_k^2> = 1/3.
        let mut rng = Pcg64::new(3, 5);
        let n = 20000;
        let mut mean = DVec3::ZERO;
        let mut sq = DVec3::ZERO;
        for _ in 0..n {
            let q = random_rotation(&mut rng);
            assert!((q.length() - 1.0).abs() < 1e-12);
            let v = q * DVec3::X;
            mean += v;
            sq += v * v;
        }
        mean /= n as f64;
        sq /= n as f64;
        assert!(mean.abs().max_element() < 0.02, "{mean}");
        assert!(
            (sq - DVec3::splat(1.0 / 3.0)).abs().max_element() < 0.02,
            "{sq}"
        );
    }

    /// The grid search equals the brute-force minimum over all pairs (exact: both take the
    /// same distances), for clouds that nearly touch (the 27-cell pass alone) and for clouds
    /// far apart (the growing shells).
    #[test]
    fn min_cross_distance_matches_brute_force() {
        use rand::{RngExt, SeedableRng};
        let mut rng = Pcg64::seed_from_u64(12);
        let mut cloud = |c: DVec3| -> Vec<DVec3> {
            (0..300)
                .map(|_| c + DVec3::new(rng.random(), rng.random(), rng.random()) * 10.0)
                .collect()
        };
        for offset in [9.5, 10.2, 25.0, 60.0] {
            let a = cloud(DVec3::ZERO);
            let b = cloud(DVec3::new(offset, 3.0, -2.0));
            let brute = a
                .iter()
                .flat_map(|p| b.iter().map(move |q| p.distance(*q)))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(min_cross_distance(&a, &b), brute, "offset {offset}");
        }
    }

    #[test]
    fn approach_distance_of_two_single_monomers() {
        let a = [DVec3::ZERO];
        let b = [DVec3::new(5.0, 0.6, 0.8)];
        // Transverse distance 1, d = 2: s = (0 - 5) + sqrt(3) relative to b's current x.
        let s = approach_distance(&a, &b, 2.0);
        assert!((s - (-5.0 + 3f64.sqrt())).abs() < 1e-12);
    }

    #[test]
    fn scene_is_centred_at_rest_and_just_out_of_contact() {
        let p = compact_pebble(60, 1);
        let mut rng = Pcg64::new(9, 0);
        let rot = random_rotation(&mut rng);
        let gap = 0.05 * p.material.r0_cm;
        let sc = Scene::build(&p, &p, rot, 200.0, gap).unwrap();
        let n = sc.state.positions_cm.len();
        assert_eq!(
            (n, sc.n_a, sc.state.contacts.len()),
            (120, 60, 2 * p.state.contacts.len())
        );
        assert!(
            (sc.gap_cm - gap).abs() < 1e-6 * gap,
            "gap {} vs {gap}",
            sc.gap_cm
        );
        let com = centroid(&sc.state.positions_cm);
        let mom = centroid(&sc.state.velocities_cm_s);
        assert!(com.abs().max_element() < 1e-18, "{com}");
        assert!(mom.abs().max_element() < 1e-12, "{mom}");
        let va = centroid(&sc.state.velocities_cm_s[..60]);
        assert!((va - DVec3::X * 100.0).length() < 1e-12);
        // B's internal geometry is rotated rigidly: pair distances are kept.
        let d0 = p.state.positions_cm[3].distance(p.state.positions_cm[17]);
        let d1 = sc.state.positions_cm[63].distance(sc.state.positions_cm[77]);
        assert!((d0 - d1).abs() < 1e-18);
        // Pointers rotate with the pebble: still pointing from i towards j.
        for c in &sc.state.contacts[p.state.contacts.len()..] {
            let e = (sc.state.positions_cm[c.j] - sc.state.positions_cm[c.i]).normalize();
            assert!((c.n_i - e).length() < 1e-9);
        }
    }

    #[test]
    fn bad_pebbles_are_rejected() {
        let p = compact_pebble(20, 2);
        assert!(check_pebble(&p, "pebble").is_ok());
        let mut loose = p.clone();
        loose.state.contacts.retain(|c| c.j != 19 && c.i != 19);
        let e = check_pebble(&loose, "pebble").unwrap_err().to_string();
        assert!(e.contains("not one connected body"), "{e}");
        let mut other = p.clone();
        other.material = Material::silicate();
        let e = Scene::build(&p, &other, DQuat::IDENTITY, 1.0, 0.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("different materials"), "{e}");
    }
}
