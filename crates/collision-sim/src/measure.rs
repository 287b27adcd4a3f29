//! The paper's contact-surface measurements on plain arrays (paper Sect. 2.2 and 4.1–4.2).
//!
//! Everything here is a pure function of positions, pebble labels and contact pairs, so it is
//! tested against hand-computable geometries and reused for any engine state.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Which of the two colliding pebbles a monomer came from.
pub type Label = u8;

/// Label of the pebble that starts at negative x and moves in +x.
pub const PEBBLE_A: Label = 0;
/// Label of the (rotated) pebble that starts at positive x and moves in -x.
pub const PEBBLE_B: Label = 1;

/// Coefficient of the Monte Carlo error law sigma(a)/a = 0.29/sqrt(N_con) (paper Eq. B1;
/// 1/(2 sqrt 3) = 0.2887 exactly for points uniform in a disk, docs/physics.md §5.4).
pub const MC_ERROR_COEFF: f64 = 0.29;

/// One contact point: the midpoint of a contacting monomer pair with one monomer in each pebble
/// (paper Sect. 2.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactPoint {
    /// Monomer index in pebble A's half of the scene.
    pub i: u32,
    /// Monomer index in pebble B's half of the scene.
    pub j: u32,
    /// Midpoint (x_i + x_j)/2 (cm).
    pub position_cm: DVec3,
}

/// Contact points of the scene (paper Sect. 2.2): midpoints of contacting pairs (i, j) with
/// `labels[i] != labels[j]`, keeping a pair only if each of the two monomers also touches at
/// least one monomer of its own pebble (this excludes isolated monomers).
pub fn contact_points(
    positions_cm: &[DVec3],
    labels: &[Label],
    pairs: &[(u32, u32)],
) -> Vec<ContactPoint> {
    assert_eq!(positions_cm.len(), labels.len(), "one label per monomer");
    let mut has_own = vec![false; positions_cm.len()];
    for &(i, j) in pairs {
        let (i, j) = (i as usize, j as usize);
        if labels[i] == labels[j] {
            has_own[i] = true;
            has_own[j] = true;
        }
    }
    let mut out: Vec<ContactPoint> = pairs
        .iter()
        .filter_map(|&(i, j)| {
            let (iu, ju) = (i as usize, j as usize);
            if labels[iu] == labels[ju] || !has_own[iu] || !has_own[ju] {
                return None;
            }
            // Order (A, B) so that the record does not depend on the engine's pair order.
            let (a, b) = if labels[iu] == PEBBLE_A {
                (i, j)
            } else {
                (j, i)
            };
            Some(ContactPoint {
                i: a,
                j: b,
                position_cm: 0.5 * (positions_cm[iu] + positions_cm[ju]),
            })
        })
        .collect();
    out.sort_by_key(|c| (c.i, c.j));
    out
}

/// Number of contacting pairs with one monomer in each pebble (no own-pebble filter).
pub fn cross_contact_count(labels: &[Label], pairs: &[(u32, u32)]) -> usize {
    pairs
        .iter()
        .filter(|&&(i, j)| labels[i as usize] != labels[j as usize])
        .count()
}

/// Radius of gyration about a fixed centre, a_g = sqrt(<|x - X|^2>) (paper Eq. 7), of the
/// components selected by `project` (identity for 3-D, drop x for the y-z plane). 0 for no points.
fn gyration_radius(
    points: impl Iterator<Item = DVec3>,
    centre: DVec3,
    project: fn(DVec3) -> DVec3,
) -> f64 {
    let mut n = 0usize;
    let mut s = 0.0;
    for p in points {
        s += project(p - centre).length_squared();
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        (s / n as f64).sqrt()
    }
}

fn drop_x(v: DVec3) -> DVec3 {
    DVec3::new(0.0, v.y, v.z)
}

/// Contact-surface radius a = sqrt(2) a_g (paper Eq. 9) of points projected on the y-z plane
/// (normal to the collision axis x), with a_g taken about the origin (the system's centre of
/// mass, paper Sect. 4.1.1). 0 when there are no points.
pub fn contact_surface_radius_cm(points_cm: &[DVec3]) -> f64 {
    std::f64::consts::SQRT_2 * gyration_radius(points_cm.iter().copied(), DVec3::ZERO, drop_x)
}

/// Pebble radius r_p = sqrt(5/3) a_g (paper Eq. 11) of monomer positions about their own
/// geometric centre. 0 for no monomers.
pub fn pebble_radius_cm(positions_cm: &[DVec3]) -> f64 {
    if positions_cm.is_empty() {
        return 0.0;
    }
    let centre = centroid(positions_cm);
    (5.0f64 / 3.0).sqrt() * gyration_radius(positions_cm.iter().copied(), centre, |v| v)
}

/// Geometric centre of a set of points (the origin for none).
pub fn centroid(points: &[DVec3]) -> DVec3 {
    if points.is_empty() {
        return DVec3::ZERO;
    }
    points.iter().copied().sum::<DVec3>() / points.len() as f64
}

/// The paper's measurement set for one collision state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Measurements {
    /// Number of contact points N_con.
    pub n_con: usize,
    /// Contact-surface radius a = sqrt(2) a_g (cm), 0 when N_con = 0 (paper Eq. 9).
    pub a_cm: f64,
    /// Pebble radius r_p = sqrt(5/3) a_g (cm) of the initial pebble (paper Eq. 11).
    pub r_p_cm: f64,
    /// a / r_p.
    pub a_over_rp: f64,
    /// N_con (r_p/r0)^-2 (paper Fig. 6 ordinate).
    pub n_con_norm: f64,
    /// Monte Carlo error of a, 0.29 a / sqrt(N_con) (cm; paper Eq. B1); `None` when N_con = 0.
    pub a_err_cm: Option<f64>,
    /// The same error on a/r_p.
    pub a_over_rp_err: Option<f64>,
}

impl Measurements {
    /// Measurements from contact points, the pebble radius and the monomer radius.
    pub fn from_points(points: &[ContactPoint], r_p_cm: f64, r0_cm: f64) -> Self {
        let pos: Vec<DVec3> = points.iter().map(|c| c.position_cm).collect();
        let n_con = pos.len();
        let a_cm = contact_surface_radius_cm(&pos);
        let a_over_rp = a_cm / r_p_cm;
        let err = monte_carlo_error(n_con);
        Self {
            n_con,
            a_cm,
            r_p_cm,
            a_over_rp,
            n_con_norm: n_con as f64 * (r_p_cm / r0_cm).powi(-2),
            a_err_cm: err.map(|e| e * a_cm),
            a_over_rp_err: err.map(|e| e * a_over_rp),
        }
    }
}

/// Relative Monte Carlo error sigma(a)/a = 0.29/sqrt(N) (paper Eq. B1); `None` for N = 0.
pub fn monte_carlo_error(n_con: usize) -> Option<f64> {
    (n_con > 0).then(|| MC_ERROR_COEFF / (n_con as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;
    use rand_pcg::Pcg64;

    /// N points on a ring of radius R in the y-z plane (any x): a_g = R, so a = sqrt(2) R.
    #[test]
    fn ring_gives_sqrt2_radius() {
        let r = 3.0e-5;
        let pts: Vec<DVec3> = (0..17)
            .map(|k| {
                let t = k as f64 * std::f64::consts::TAU / 17.0;
                DVec3::new(1e-4 * (k as f64 - 8.0), r * t.cos(), r * t.sin())
            })
            .collect();
        let a = contact_surface_radius_cm(&pts);
        assert!((a - 2f64.sqrt() * r).abs() < 1e-15, "{a}");
    }

    /// Uniform disk of radius R: <r^2> = R^2/2, so a -> R; the spread follows 0.29/sqrt(N).
    #[test]
    fn uniform_disk_gives_its_radius_within_mc_error() {
        let mut rng = Pcg64::new(7, 1);
        let radius = 2.0;
        let n = 4000;
        let pts: Vec<DVec3> = (0..n)
            .map(|_| {
                let r = radius * rng.random::<f64>().sqrt();
                let t = std::f64::consts::TAU * rng.random::<f64>();
                DVec3::new(rng.random::<f64>(), r * t.cos(), r * t.sin())
            })
            .collect();
        let a = contact_surface_radius_cm(&pts);
        let sigma = monte_carlo_error(n).unwrap() * radius;
        assert!((a - radius).abs() < 4.0 * sigma, "a = {a}, sigma = {sigma}");
    }

    /// Uniform ball of radius R: <r^2> = 3R^2/5, so r_p -> R (about the centroid, anywhere).
    #[test]
    fn uniform_ball_gives_its_radius() {
        let mut rng = Pcg64::new(11, 3);
        let radius = 5.0e-4;
        let centre = DVec3::new(1.0, -2.0, 0.5);
        let mut pts = Vec::new();
        while pts.len() < 20000 {
            let v = DVec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - DVec3::ONE;
            if v.length_squared() <= 1.0 {
                pts.push(centre + radius * v);
            }
        }
        let rp = pebble_radius_cm(&pts);
        assert!((rp / radius - 1.0).abs() < 0.01, "r_p/R = {}", rp / radius);
    }

    /// Two monomers on the surface of a sphere: exact r_p = sqrt(5/3) |d|/2 about the midpoint.
    #[test]
    fn two_points_pebble_radius_exact() {
        let pts = [DVec3::new(1.0, 2.0, 3.0), DVec3::new(1.0, 2.0, 5.0)];
        assert!((pebble_radius_cm(&pts) - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
    }

    /// A chain A0-A1 | B2-B3 touching at A1-B2, plus an isolated A4 touching B3 only: the
    /// isolated pair is excluded (A4 has no own-pebble contact).
    #[test]
    fn contact_points_require_own_pebble_contacts() {
        let pos = [
            DVec3::new(-3.0, 0.0, 0.0),
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(3.0, 0.0, 0.0),
            DVec3::new(3.0, 2.0, 0.0),
        ];
        let labels = [PEBBLE_A, PEBBLE_A, PEBBLE_B, PEBBLE_B, PEBBLE_A];
        let pairs = [(0, 1), (2, 1), (2, 3), (3, 4)];
        let cp = contact_points(&pos, &labels, &pairs);
        assert_eq!(cp.len(), 1);
        assert_eq!((cp[0].i, cp[0].j), (1, 2));
        assert_eq!(cp[0].position_cm, DVec3::ZERO);
        assert_eq!(cross_contact_count(&labels, &pairs), 2);
    }

    #[test]
    fn measurements_and_error_law() {
        let pts: Vec<ContactPoint> = [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0)]
            .iter()
            .enumerate()
            .map(|(k, &(y, z))| ContactPoint {
                i: k as u32,
                j: 10 + k as u32,
                position_cm: DVec3::new(0.0, y, z),
            })
            .collect();
        let m = Measurements::from_points(&pts, 4.0, 0.5);
        assert_eq!(m.n_con, 4);
        assert!((m.a_cm - 2f64.sqrt()).abs() < 1e-15);
        assert!((m.a_over_rp - 2f64.sqrt() / 4.0).abs() < 1e-15);
        assert!((m.n_con_norm - 4.0 / 64.0).abs() < 1e-15);
        assert!((m.a_err_cm.unwrap() - 0.29 / 2.0 * 2f64.sqrt()).abs() < 1e-15);
        let none = Measurements::from_points(&[], 4.0, 0.5);
        assert_eq!((none.n_con, none.a_cm, none.a_err_cm), (0, 0.0, None));
    }

    proptest::proptest! {
        /// a depends only on the y-z projection about the x-axis: invariant under rotations
        /// about x and translations along x; r_p is invariant under any rigid motion.
        #[test]
        fn measures_are_invariant_under_their_symmetries(
            seed in 0u64..1000, angle in 0.0f64..6.3, shift in -1.0f64..1.0,
            axis in proptest::array::uniform3(-1.0f64..1.0),
        ) {
            let mut rng = Pcg64::new(seed as u128, 2);
            let pts: Vec<DVec3> = (0..40)
                .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()) - DVec3::splat(0.5))
                .collect();
            let rx = glam::DQuat::from_rotation_x(angle);
            let moved: Vec<DVec3> = pts.iter().map(|&p| rx * p + DVec3::X * shift).collect();
            let a0 = contact_surface_radius_cm(&pts);
            proptest::prop_assert!((contact_surface_radius_cm(&moved) - a0).abs() < 1e-12 * a0);
            let ax = DVec3::from_array(axis);
            proptest::prop_assume!(ax.length() > 1e-3);
            let q = glam::DQuat::from_axis_angle(ax.normalize(), angle);
            let rigid: Vec<DVec3> = pts.iter().map(|&p| q * p + ax * shift).collect();
            let r0 = pebble_radius_cm(&pts);
            proptest::prop_assert!((pebble_radius_cm(&rigid) - r0).abs() < 1e-12 * r0);
        }
    }
}
