//! The interaction of one pair of identical monomers in contact (docs/physics.md §1.2-1.6;
//! Dominik & Tielens 1997, Wada et al. 2007).
//!
//! Conventions: `e` is the unit vector from the centre of monomer i to the centre of (the image
//! of) monomer j, `d` their distance, `delta = 2 r0 - d` the compression. Forces and torques are
//! those acting on i (and j), F_n > 0 is repulsive.

use glam::DVec3;

use crate::jkr;
use crate::MaterialConstants;

/// sqrt(X_BREAK) = 6^(-1/3): end of the stable JKR branch in y = sqrt(a/a0).
const Y_BREAK: f64 = 0.550_321_208_149_104_5;
/// delta/delta_0 at the break point, -(3/2) 6^(-1/3).
pub const DELTA_NORM_BREAK: f64 = -0.825_481_812_223_656_7;

/// Contact radius ratio x = a/a0 on the stable JKR branch for a compression
/// `delta_over_delta0` = delta/delta_0 (docs/physics.md §1.2).
///
/// Solves the quartic 3y^4 - 2y - d = 0 in y = sqrt(x) by Newton's method started to the right
/// of the root: g(y) = 3y^4 - 2y - d is increasing and convex for y > 6^(-1/3), so the
/// iterates decrease monotonically onto the largest root and never leave the stable branch.
/// The start is y = 1 for d <= 1 (g(1) = 1 - d >= 0) and y = d^(1/4) for d > 1
/// (g = 2d - 2 d^(1/4) > 0). The start depends only on `d`, so the result is a pure function
/// of the compression (this keeps restarts bit-identical; no warm start from history).
/// Below the branch end (d <= -delta_c/delta_0) and for NaN it returns the break value
/// x = 6^(-2/3); it never returns NaN for finite or infinite input.
pub fn contact_radius_ratio(delta_over_delta0: f64) -> f64 {
    let y = contact_radius_sqrt(delta_over_delta0);
    if y <= Y_BREAK {
        jkr::X_BREAK
    } else {
        y * y
    }
}

/// Range of delta/delta_0 of the fast inversion (where nearly every contact of an aggregate
/// sits: -0.36 delta_c .. 3 delta_0).
const FAST_D_LO: f64 = -0.3;
const FAST_D_HI: f64 = 3.0;
/// Least-squares Chebyshev fit of y(d) on [FAST_D_LO, FAST_D_HI], degree 8, as a monomial in
/// t = (d - 1.35) / 1.65; max error 4.2e-5, so two Newton steps reach rounding
/// (error 2.3 e^2 per step: 4e-9, then < 1e-16).
const Y_FIT: [f64; 9] = [
    1.0329945717934699,
    0.14690936052589937,
    -0.03683607050270044,
    0.015768929334060166,
    -0.008287595462146115,
    0.0016064185929096993,
    3.118408037942693e-05,
    0.0040973740847076,
    -0.003056740882575714,
];

/// y = sqrt(a/a0), see [`contact_radius_ratio`].
///
/// Fast path for FAST_D_LO <= d <= FAST_D_HI: a fixed polynomial start and exactly two Newton
/// steps (no data-dependent iteration count, still a pure function of d). Elsewhere the
/// monotone Newton iteration below.
#[inline(always)]
pub(crate) fn contact_radius_sqrt(d: f64) -> f64 {
    if in_fast_range(d) {
        return contact_radius_sqrt_fast(d);
    }
    contact_radius_sqrt_iterative(d)
}

/// True where [`contact_radius_sqrt_fast`] is the inversion (FAST_D_LO <= d <= FAST_D_HI).
#[inline(always)]
pub(crate) fn in_fast_range(d: f64) -> bool {
    (FAST_D_LO..=FAST_D_HI).contains(&d)
}

/// The fast path of [`contact_radius_sqrt`] without its range test: branch-free, so the
/// engine's pair pass evaluates it for a block of contacts at once (their dependency chains
/// of ~20 multiply-adds and two divisions overlap) and falls back where
/// [`in_fast_range`] is false.
#[inline(always)]
pub(crate) fn contact_radius_sqrt_fast(d: f64) -> f64 {
    let t = (d - 0.5 * (FAST_D_LO + FAST_D_HI)) * (2.0 / (FAST_D_HI - FAST_D_LO));
    let mut y = Y_FIT[8];
    for k in (0..8).rev() {
        y = y * t + Y_FIT[k];
    }
    for _ in 0..2 {
        let y3 = y * y * y;
        y -= (3.0 * y3 * y - 2.0 * y - d) / (12.0 * y3 - 2.0);
    }
    y
}

/// The monotone Newton iteration of [`contact_radius_ratio`] (any d).
#[inline(never)]
fn contact_radius_sqrt_iterative(d: f64) -> f64 {
    // NaN and anything at or below the branch end map to the break point.
    if d.is_nan() || d <= DELTA_NORM_BREAK {
        return Y_BREAK;
    }
    if d == f64::INFINITY {
        return f64::MAX.sqrt().sqrt();
    }
    let mut y = if d > 1.0 { d.sqrt().sqrt() } else { 1.0 };
    // Monotone Newton: stop as soon as an iterate fails to decrease (rounding floor reached).
    // Near the double root at the branch end convergence is linear at first, hence the cap.
    for _ in 0..200 {
        let y3 = y * y * y;
        let g = 3.0 * y3 * y - 2.0 * y - d;
        let gp = 12.0 * y3 - 2.0;
        if !(g > 0.0 && gp > 0.0) {
            break;
        }
        let y_new = y - g / gp;
        if y_new.partial_cmp(&y) != Some(std::cmp::Ordering::Less) {
            break;
        }
        y = y_new;
    }
    y.max(Y_BREAK)
}

/// The JKR normal interaction at a given compression.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalForce {
    /// Contact radius ratio a/a0 on the stable branch.
    pub a_over_a0: f64,
    /// Normal force (dyn), positive = repulsive: F = 4 F_c (x^3 - x^(3/2)).
    pub force_dyn: f64,
}

/// JKR normal force at compression `delta_cm` (docs/physics.md §1.2).
#[inline(always)]
pub fn normal_force(c: &MaterialConstants, delta_cm: f64) -> NormalForce {
    let y = contact_radius_sqrt(delta_cm / c.delta_0_cm);
    NormalForce {
        a_over_a0: y * y,
        force_dyn: force_from_sqrt_ratio_dyn(c, y),
    }
}

/// F = 4 F_c (x^3 - x^(3/2)) from y = sqrt(x) (docs/physics.md §1.2).
#[inline(always)]
pub(crate) fn force_from_sqrt_ratio_dyn(c: &MaterialConstants, y: f64) -> f64 {
    let y3 = y * y * y;
    4.0 * c.f_c_dyn * y3 * (y3 - 1.0)
}

/// Stored normal energy at contact radius ratio `x`, relative to the contact at creation
/// (delta = 0, x = X_MAKE): U_n(x) - U_n(X_MAKE), so making a contact costs nothing.
#[inline]
pub fn normal_energy_erg(c: &MaterialConstants, x: f64) -> f64 {
    (jkr::potential_norm(x) - jkr::potential_norm(jkr::X_MAKE)) * c.f_c_dyn * c.delta_c_cm
}

/// History of one contact (docs/physics.md §1.3): the contact pointers of both ends in the lab
/// frame (unit vectors from each centre to the contact point, fixed in each body) and the
/// accumulated twisting angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactState {
    /// Pointer of monomer i (lab frame, unit).
    pub n_i: DVec3,
    /// Pointer of monomer j (lab frame, unit).
    pub n_j: DVec3,
    /// Twisting angle phi_t (rad), integrated from (omega_i - omega_j) . e.
    pub twist_rad: f64,
}

impl ContactState {
    /// A fresh contact: n_i = e, n_j = -e, no twist (docs/physics.md §1.3).
    pub fn fresh(e: DVec3) -> Self {
        Self {
            n_i: e,
            n_j: -e,
            twist_rad: 0.0,
        }
    }

    /// Sliding displacement zeta = r0(n_i - n_j) - [r0(n_i - n_j).e] e (docs/physics.md §1.4).
    #[inline]
    pub fn sliding_cm(&self, c: &MaterialConstants, e: DVec3) -> DVec3 {
        let u = c.r0_cm * (self.n_i - self.n_j);
        u - u.dot(e) * e
    }

    /// Rolling displacement xi = R (n_i + n_j) (docs/physics.md §1.5).
    #[inline(always)]
    pub fn rolling_cm(&self, c: &MaterialConstants) -> DVec3 {
        c.r_reduced_cm * (self.n_i + self.n_j)
    }

    /// Elastic energies stored in the tangential springs.
    pub fn spring_energies(&self, c: &MaterialConstants, e: DVec3) -> SpringEnergies {
        SpringEnergies {
            sliding_erg: 0.5 * c.k_s_dyn_cm * self.sliding_cm(c, e).length_squared(),
            rolling_erg: 0.5 * c.k_r_dyn_cm * self.rolling_cm(c).length_squared(),
            twisting_erg: 0.5 * c.k_t_erg * self.twist_rad * self.twist_rad,
        }
    }

    /// The irreversible pointer corrections of docs/physics.md §1.6 (Seizinger order: sliding,
    /// rolling, twisting). Each spring stretched past its critical value is reset to exactly
    /// that value. Returns the energy dissipated per channel, k * crit * (|stretch| - crit)
    /// (docs/physics.md §1.6). This is the continuum friction work; the stored-energy drop of the
    /// reset is larger by 1/2 k (excess)^2, but with the forces evaluated after the reset
    /// (as here) the kicks do exactly that much less work on the spring, so the ledger
    /// balances to second order in the per-step excess (docs/physics-notes.md).
    pub fn apply_plastic_corrections(&mut self, c: &MaterialConstants, e: DVec3) -> Dissipation {
        let mut out = Dissipation::default();
        let zeta = self.sliding_cm(c, e);
        // Compare squares first: the square root is only needed when a correction happens.
        if zeta.length_squared() > c.xi_s_crit_cm * c.xi_s_crit_cm {
            let zeta_len = zeta.length();
            let dz = (1.0 - c.xi_s_crit_cm / zeta_len) * zeta;
            let h = 0.5 / c.r0_cm;
            self.n_i = (self.n_i - alpha(self.n_i, dz) * h * dz).normalize();
            self.n_j = (self.n_j + alpha(self.n_j, dz) * h * dz).normalize();
            out.sliding_erg = c.k_s_dyn_cm * c.xi_s_crit_cm * (zeta_len - c.xi_s_crit_cm);
        }
        let xi = self.rolling_cm(c);
        if xi.length_squared() > c.xi_crit_cm * c.xi_crit_cm {
            let xi_len = xi.length();
            let dx = (1.0 - c.xi_crit_cm / xi_len) * xi;
            let h = 0.5 / c.r_reduced_cm;
            self.n_i = (self.n_i - alpha(self.n_i, dx) * h * dx).normalize();
            self.n_j = (self.n_j - alpha(self.n_j, dx) * h * dx).normalize();
            out.rolling_erg = c.k_r_dyn_cm * c.xi_crit_cm * (xi_len - c.xi_crit_cm);
        }
        // Test |phi| (Seizinger tests only the positive side; docs/physics.md §1.6).
        let phi_abs = self.twist_rad.abs();
        if phi_abs > c.phi_t_crit_rad {
            let crit = c.phi_t_crit_rad;
            out.twisting_erg = c.k_t_erg * crit * (phi_abs - crit);
            self.twist_rad = crit.copysign(self.twist_rad);
        }
        out
    }

    /// Force on i and torques on i and j from the sliding, rolling and twisting springs
    /// (docs/physics.md §1.4-1.5), for centre distance `d_cm` along `e`.
    #[inline]
    pub fn tangential_loads(&self, c: &MaterialConstants, e: DVec3, d_cm: f64) -> TangentialLoads {
        // Sliding: F_i = -k_s lambda zeta, lambda = [r0(n_i - n_j).e]/d;
        // M_i = -r0 k_s (n_i x zeta), M_j = +r0 k_s (n_j x zeta).
        let u = c.r0_cm * (self.n_i - self.n_j);
        let ue = u.dot(e);
        let zeta = u - ue * e;
        let ks_zeta = c.k_s_dyn_cm * zeta;
        let force_i = -(ue / d_cm) * ks_zeta;
        let mut torque_i = -c.r0_cm * self.n_i.cross(ks_zeta);
        let mut torque_j = c.r0_cm * self.n_j.cross(ks_zeta);
        // Rolling: M_i = -R k_r (n_i x xi), M_j = -R k_r (n_j x xi).
        let kr_xi = (c.r_reduced_cm * c.k_r_dyn_cm) * self.rolling_cm(c);
        torque_i -= self.n_i.cross(kr_xi);
        torque_j -= self.n_j.cross(kr_xi);
        // Twisting: M_i = -k_t phi e, M_j = +k_t phi e.
        let tw = (c.k_t_erg * self.twist_rad) * e;
        torque_i -= tw;
        torque_j += tw;
        TangentialLoads {
            force_i_dyn: force_i,
            torque_i_dyn_cm: torque_i,
            torque_j_dyn_cm: torque_j,
        }
    }
}

/// The sliding and rolling displacements of a contact and r0 (n_i - n_j).e, shared by the
/// plastic-correction tests and the loads of the engine's pair pass.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct SpringParts {
    ue: f64,
    zeta: DVec3,
    xi: DVec3,
}

impl ContactState {
    /// The displacements of [`Self::sliding_cm`] and [`Self::rolling_cm`] (same arithmetic).
    #[inline(always)]
    pub(crate) fn spring_parts(&self, c: &MaterialConstants, e: DVec3) -> SpringParts {
        let u = c.r0_cm * (self.n_i - self.n_j);
        let ue = u.dot(e);
        SpringParts {
            ue,
            zeta: u - ue * e,
            xi: self.rolling_cm(c),
        }
    }

    /// [`Self::apply_plastic_corrections`] when a spring is past its critical value (the same
    /// tests on the same values, so nothing changes otherwise); returns the parts of the state
    /// after the corrections and the dissipation (`None` when no correction happened).
    #[inline(always)]
    pub(crate) fn correct(
        &mut self,
        c: &MaterialConstants,
        e: DVec3,
    ) -> (SpringParts, Option<Dissipation>) {
        let p = self.spring_parts(c, e);
        if p.zeta.length_squared() > c.xi_s_crit_cm * c.xi_s_crit_cm
            || p.xi.length_squared() > c.xi_crit_cm * c.xi_crit_cm
            || self.twist_rad.abs() > c.phi_t_crit_rad
        {
            let d = self.apply_plastic_corrections(c, e);
            (self.spring_parts(c, e), Some(d))
        } else {
            (p, None)
        }
    }

    /// [`Self::tangential_loads`] from precomputed parts, with `inv_d = 1 / d`; each
    /// monomer's sliding and rolling torques are summed before one cross product.
    #[inline(always)]
    pub(crate) fn loads_from_parts(
        &self,
        c: &MaterialConstants,
        e: DVec3,
        inv_d: f64,
        p: &SpringParts,
    ) -> TangentialLoads {
        // Sliding: F_i = -k_s lambda zeta, lambda = [r0(n_i - n_j).e]/d;
        // M_i = -r0 k_s (n_i x zeta), M_j = +r0 k_s (n_j x zeta).
        // Rolling: M_i = -R k_r (n_i x xi), M_j = -R k_r (n_j x xi).
        // Twisting: M_i = -k_t phi e, M_j = +k_t phi e.
        let ks_zeta = c.k_s_dyn_cm * p.zeta;
        let force_i = -(p.ue * inv_d) * ks_zeta;
        let slide = c.r0_cm * ks_zeta;
        let roll = (c.r_reduced_cm * c.k_r_dyn_cm) * p.xi;
        let tw = (c.k_t_erg * self.twist_rad) * e;
        TangentialLoads {
            force_i_dyn: force_i,
            torque_i_dyn_cm: -self.n_i.cross(slide + roll) - tw,
            torque_j_dyn_cm: self.n_j.cross(slide - roll) + tw,
        }
    }
}

/// alpha = 1 / [1 - (n.D)^2/|D|^2] compensates the renormalisation of a pointer moved by D
/// (docs/physics.md §1.6). Guarded: D nearly along n (unphysical) falls back to alpha = 1.
#[inline]
fn alpha(n: DVec3, d: DVec3) -> f64 {
    let d2 = d.length_squared();
    if d2 == 0.0 {
        return 1.0;
    }
    let nd = n.dot(d);
    let den = 1.0 - nd * nd / d2;
    if den > 1e-3 {
        1.0 / den
    } else {
        1.0
    }
}

/// Force on i and torques from the tangential springs of one contact.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TangentialLoads {
    /// Sliding force on i (the force on j is its negative).
    pub force_i_dyn: DVec3,
    /// Torque on i.
    pub torque_i_dyn_cm: DVec3,
    /// Torque on j.
    pub torque_j_dyn_cm: DVec3,
}

/// Elastic energies of the tangential springs of one contact.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpringEnergies {
    /// 1/2 k_s |zeta|^2.
    pub sliding_erg: f64,
    /// 1/2 k_r |xi|^2.
    pub rolling_erg: f64,
    /// 1/2 k_t phi^2.
    pub twisting_erg: f64,
}

impl SpringEnergies {
    /// Sum of the three springs.
    pub fn total_erg(&self) -> f64 {
        self.sliding_erg + self.rolling_erg + self.twisting_erg
    }
}

/// Energy dissipated by the plastic corrections of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dissipation {
    /// Rolling channel.
    pub rolling_erg: f64,
    /// Sliding channel.
    pub sliding_erg: f64,
    /// Twisting channel.
    pub twisting_erg: f64,
}

/// Damping coefficient k_n m0 / t_c of the normal damping force (docs/physics.md §2):
/// F_i = -k_n (m0/t_c) [(v_i - v_j).e] e.
#[inline]
pub fn damping_coefficient_g_s(c: &MaterialConstants, k_n: f64) -> f64 {
    k_n * c.m0_g / c.t_c_s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Material;
    use glam::DQuat;

    #[test]
    fn branch_constants() {
        assert!((Y_BREAK - jkr::X_BREAK.sqrt()).abs() < 1e-16);
        assert!((DELTA_NORM_BREAK - jkr::delta_norm(jkr::X_BREAK)).abs() < 1e-15);
    }

    /// Issue 2 §3 extremes: a(delta) accurate to 1e-12 relative from just above -delta_c
    /// to a compression of 20 delta_0. Truth: x_true -> delta(x_true) (closed form, jkr.rs)
    /// -> solver. Near the branch end the root is a near-double root: an input rounding of
    /// ~2e-16 in delta/delta_0 moves the root by ~2e-16 / (9 X_BREAK eps) for
    /// x = X_BREAK (1 + eps), so the forward test starts at eps = 1e-3, i.e. at
    /// delta = -delta_c (1 - 5e-7); closer to the branch end the backward error
    /// |delta(x) - delta| is checked instead (a few ulp).
    #[test]
    fn inversion_is_accurate_over_the_whole_branch() {
        let x_hi = contact_radius_ratio(20.0);
        assert!(jkr::delta_norm(x_hi) >= 20.0 * (1.0 - 1e-14));
        let x_lo = jkr::X_BREAK * (1.0 + 1e-3);
        assert!((jkr::delta_norm(x_lo) - DELTA_NORM_BREAK) / -DELTA_NORM_BREAK < 6e-7);
        let n = 20_000;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            // Geometric spacing concentrates samples near the branch end.
            let x_true = x_lo * (x_hi / x_lo).powf(t);
            let x = contact_radius_ratio(jkr::delta_norm(x_true));
            let err = ((x - x_true) / x_true).abs();
            assert!(err < 1e-12, "x = {x_true}: rel err {err}");
        }
        for k in 0..=1000 {
            let eps = 1e-3 * 1e-9f64.powf(k as f64 / 1000.0);
            let d = jkr::delta_norm(jkr::X_BREAK * (1.0 + eps));
            let x = contact_radius_ratio(d);
            assert!((jkr::delta_norm(x) - d).abs() < 1e-15, "eps = {eps}");
        }
    }

    /// The fast path (polynomial start + two Newton steps) agrees with the monotone iteration
    /// to a few ulp over its whole range, and both sides of its ends are continuous.
    #[test]
    fn fast_inversion_matches_iteration() {
        let n = 200_000;
        let mut worst = 0.0f64;
        for k in 0..=n {
            let d = FAST_D_LO + (FAST_D_HI - FAST_D_LO) * k as f64 / n as f64;
            let a = contact_radius_sqrt(d);
            let b = contact_radius_sqrt_iterative(d);
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 1e-15, "worst relative difference {worst:e}");
        for d in [FAST_D_LO, FAST_D_HI] {
            let (lo, hi) = (d - 1e-12, d + 1e-12);
            assert!((contact_radius_sqrt(lo) - contact_radius_sqrt(hi)).abs() < 1e-12);
        }
    }

    #[test]
    fn inversion_never_returns_nan() {
        for &d in &[
            f64::NAN,
            f64::NEG_INFINITY,
            -1e300,
            -1.0,
            DELTA_NORM_BREAK,
            -0.8254,
            0.0,
            1.0,
            1e6,
            1e300,
            f64::INFINITY,
        ] {
            let x = contact_radius_ratio(d);
            assert!(x.is_finite() && x >= jkr::X_BREAK, "d = {d}: x = {x}");
        }
        // Exactly at creation (delta = 0) the stable root is X_MAKE, at equilibrium 1.
        assert!((contact_radius_ratio(0.0) - jkr::X_MAKE).abs() < 1e-15);
        assert_eq!(contact_radius_ratio(1.0), 1.0);
    }

    /// docs/physics.md §1.2: a0 is the zero-force contact radius (delta = delta_0 -> F = 0), the
    /// force at breaking is -(5/9) F_c and at creation -(8/9) F_c.
    #[test]
    fn normal_force_reference_points() {
        let c = Material::ice().constants().unwrap();
        let eq = normal_force(&c, c.delta_0_cm);
        assert!((eq.a_over_a0 - 1.0).abs() < 1e-14);
        assert!(eq.force_dyn.abs() < 1e-13 * c.f_c_dyn);
        let br = normal_force(&c, -c.delta_c_cm * (1.0 - 1e-12));
        assert!(
            (br.force_dyn / c.f_c_dyn + 5.0 / 9.0).abs() < 1e-5,
            "{}",
            br.force_dyn / c.f_c_dyn
        );
        let mk = normal_force(&c, 0.0);
        assert!((mk.force_dyn / c.f_c_dyn + 8.0 / 9.0).abs() < 1e-14);
        // Normal stiffness at equilibrium (6/5) E* a0 (docs/physics.md §1.2), by central
        // difference.
        let h = 1e-6 * c.delta_0_cm;
        let k = (normal_force(&c, c.delta_0_cm + h).force_dyn
            - normal_force(&c, c.delta_0_cm - h).force_dyn)
            / (2.0 * h);
        assert!(((k - c.k_normal_dyn_cm) / c.k_normal_dyn_cm).abs() < 1e-6);
    }

    /// E_break = U_n(x=1) - U_n(x=6^(-2/3)) in magnitude, 1.5426 F_c delta_c (docs/physics.md
    /// §1.2);
    /// the stored normal energy is zero at creation and e_cycle at the break point.
    #[test]
    fn normal_energy_reference_points() {
        let c = Material::ice().constants().unwrap();
        assert_eq!(normal_energy_erg(&c, jkr::X_MAKE), 0.0);
        let e_break = normal_energy_erg(&c, jkr::X_BREAK) - normal_energy_erg(&c, 1.0);
        assert!(((e_break - c.e_break_erg) / c.e_break_erg).abs() < 1e-12);
        assert!((e_break / (c.f_c_dyn * c.delta_c_cm) - 1.5426).abs() < 1e-4);
        let cyc = normal_energy_erg(&c, jkr::X_BREAK);
        assert!(((cyc - c.e_cycle_erg) / c.e_cycle_erg).abs() < 1e-12);
    }

    /// The tangential loads are minus the gradients of the spring energies: check by a
    /// virtual rotation of monomer i (torque) and a virtual displacement of j (force).
    #[test]
    fn tangential_loads_are_energy_gradients() {
        let c = Material::ice().constants().unwrap();
        let e = DVec3::new(0.3, -0.5, 0.8).normalize();
        let d = 2.0 * c.r0_cm - c.delta_0_cm;
        let tilt = |v: DVec3, a: DVec3| (DQuat::from_scaled_axis(a) * v).normalize();
        let s = ContactState {
            n_i: tilt(e, DVec3::new(1e-3, 2e-3, 0.0)),
            n_j: tilt(-e, DVec3::new(-2e-3, 0.5e-3, 1e-3)),
            twist_rad: 0.01,
        };
        let loads = s.tangential_loads(&c, e, d);
        let energy = |s: &ContactState, e: DVec3| {
            let w = s.spring_energies(&c, e);
            w.sliding_erg + w.rolling_erg
        };
        let h = 1e-7;
        for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
            let mut p = s;
            p.n_i = DQuat::from_scaled_axis(h * axis) * s.n_i;
            let mut m = s;
            m.n_i = DQuat::from_scaled_axis(-h * axis) * s.n_i;
            let du = (energy(&p, e) - energy(&m, e)) / (2.0 * h);
            // Twist torque: -k_t phi e . axis.
            let expected = -du - c.k_t_erg * s.twist_rad * e.dot(axis);
            let got = loads.torque_i_dyn_cm.dot(axis);
            assert!(
                (got - expected).abs() < 1e-6 * loads.torque_i_dyn_cm.length(),
                "{got} vs {expected}"
            );
            // Force on i: move i by -h axis <=> r = x_j - x_i grows by h axis.
            let r = d * e;
            let ep = (r + h * c.r0_cm * axis).normalize();
            let dp = (r + h * c.r0_cm * axis).length();
            let em = (r - h * c.r0_cm * axis).normalize();
            let dm = (r - h * c.r0_cm * axis).length();
            let _ = (dp, dm);
            let du_dr = (energy(&s, ep) - energy(&s, em)) / (2.0 * h * c.r0_cm);
            // F_i = -dU/dx_i = +dU/dr.
            let fi = loads.force_i_dyn.dot(axis);
            assert!(
                (fi - du_dr).abs() < 1e-6 * loads.force_i_dyn.length().max(1e-30),
                "{fi} vs {du_dr}"
            );
        }
    }

    /// Issue 2 §3 extremes: a pointer correction exactly at a critical displacement neither
    /// loses nor creates energy (strict inequality), and just above it dissipates exactly the
    /// drop of stored energy, which is >= 0 and k crit excess to first order.
    #[test]
    fn correction_at_exactly_critical_is_energy_neutral() {
        let c = Material::ice().constants().unwrap();
        let e = DVec3::X;
        // Twisting exactly at +-phi_crit: untouched, nothing dissipated.
        for sign in [1.0, -1.0] {
            let mut s = ContactState::fresh(e);
            s.twist_rad = sign * c.phi_t_crit_rad;
            let before = s;
            let d = s.apply_plastic_corrections(&c, e);
            assert_eq!(d, Dissipation::default());
            assert_eq!(s, before);
            // 1 % past it on either side: reset to the critical angle with k phi_c excess.
            s.twist_rad = sign * 1.01 * c.phi_t_crit_rad;
            let u0 = s.spring_energies(&c, e).twisting_erg;
            let d = s.apply_plastic_corrections(&c, e);
            assert_eq!(s.twist_rad, sign * c.phi_t_crit_rad);
            let u1 = s.spring_energies(&c, e).twisting_erg;
            // Dissipated k phi_c excess; the drop exceeds it by 1/2 k excess^2.
            let excess = 0.01 * c.phi_t_crit_rad;
            assert!((d.twisting_erg - c.k_t_erg * c.phi_t_crit_rad * excess).abs() <= 1e-12 * u0);
            let second = 0.5 * c.k_t_erg * excess * excess;
            assert!(((u0 - u1) - d.twisting_erg - second).abs() <= 1e-12 * u0);
        }
        // Rolling: tilt both pointers so |xi| is at (or a hair under) xi_crit.
        let mut s = ContactState::fresh(e);
        let ang = (c.xi_crit_cm / (2.0 * c.r_reduced_cm)).asin();
        s.n_i = DQuat::from_rotation_z(ang) * e;
        s.n_j = DQuat::from_rotation_z(-ang) * -e;
        let xi = s.rolling_cm(&c).length();
        let rel = (xi - c.xi_crit_cm) / c.xi_crit_cm;
        assert!(rel.abs() < 1e-12, "{rel}");
        let mut t = s;
        // Scale so that |xi| <= xi_crit exactly in floating point.
        if xi > c.xi_crit_cm {
            t.n_i = DQuat::from_rotation_z(ang * (1.0 - 1e-12)) * e;
            t.n_j = DQuat::from_rotation_z(-ang * (1.0 - 1e-12)) * -e;
        }
        let before = t;
        let w0 = t.spring_energies(&c, e).total_erg();
        let d = t.apply_plastic_corrections(&c, e);
        assert_eq!(d, Dissipation::default());
        assert_eq!(t, before);
        assert_eq!(t.spring_energies(&c, e).total_erg(), w0);
        // 10 % past critical: k_r xi_c (|xi| - xi_c), the drop minus 1/2 k_r (|xi| - xi_c)^2.
        let a2 = (1.1 * c.xi_crit_cm / (2.0 * c.r_reduced_cm)).asin();
        let mut u = ContactState {
            n_i: DQuat::from_rotation_z(a2) * e,
            n_j: DQuat::from_rotation_z(-a2) * -e,
            twist_rad: 0.0,
        };
        let w0 = u.spring_energies(&c, e).total_erg();
        let d = u.apply_plastic_corrections(&c, e);
        let w1 = u.spring_energies(&c, e).total_erg();
        let excess = 0.1 * c.xi_crit_cm;
        let second = 0.5 * c.k_r_dyn_cm * excess * excess;
        assert!(
            ((w0 - w1) - d.rolling_erg - second).abs() < 1e-4 * w0,
            "{} {} {}",
            w0 - w1,
            d.rolling_erg,
            second
        );
        let after = (u.rolling_cm(&c).length() - c.xi_crit_cm) / c.xi_crit_cm;
        assert!(after.abs() < 1e-5, "{after}");
        let first_order = c.k_r_dyn_cm * c.xi_crit_cm * excess;
        assert!(((d.rolling_erg - first_order) / first_order).abs() < 1e-6);
        assert!(d.sliding_erg == 0.0);
    }

    /// docs/physics.md §6.1 quarter-turn test, kinematically imposed: monomer i rolls without slip
    /// a quarter orbit around a fixed monomer j (body rotation 2 alpha for orbit alpha). The
    /// rolling dissipation must be E_roll - k_r xi_crit^2 (the first xi_crit of path only
    /// loads the spring; the spring energy 1/2 k_r xi_c^2 stays stored and the other half of
    /// k_r xi_c^2 is the first-path elastic work), with no sliding or twisting loss.
    #[test]
    fn quarter_turn_rolling_dissipates_e_roll() {
        let c = Material::ice().constants().unwrap();
        let steps = 20_000;
        let d_alpha = std::f64::consts::FRAC_PI_2 / steps as f64;
        // Centre of i relative to fixed j at orbit angle alpha: 2 r0 (cos a, sin a, 0).
        let e_at = |a: f64| -DVec3::new(a.cos(), a.sin(), 0.0);
        let mut s = ContactState::fresh(e_at(0.0));
        let body_step = DQuat::from_rotation_z(2.0 * d_alpha);
        let mut diss = Dissipation::default();
        for k in 1..=steps {
            let e = e_at(k as f64 * d_alpha);
            s.n_i = (body_step * s.n_i).normalize();
            let d = s.apply_plastic_corrections(&c, e);
            diss.rolling_erg += d.rolling_erg;
            diss.sliding_erg += d.sliding_erg;
            diss.twisting_erg += d.twisting_erg;
        }
        // Each step overshoots the critical stretch by D = r0 dalpha and books k xi_c D, so
        // the sum is exact up to rounding and the sub-critical start; tolerance 1e-4.
        let expected = c.e_roll_erg - c.k_r_dyn_cm * c.xi_crit_cm * c.xi_crit_cm;
        let rel = (diss.rolling_erg - expected) / expected;
        eprintln!("quarter-turn rolling: {:e} erg vs E_roll - k_r xi_c^2 = {expected:e} erg ({rel:.1e}); sliding {:e}, twisting {:e}", diss.rolling_erg, diss.sliding_erg, diss.twisting_erg);
        assert!(
            rel.abs() < 1e-3,
            "rolling dissipation {} vs {expected}: {rel}",
            diss.rolling_erg
        );
        assert!(diss.sliding_erg.abs() < 1e-9 * expected);
        assert_eq!(diss.twisting_erg, 0.0);
    }

    /// Sliding analogue: both pointers turned in the same sense (n_i + n_j stays 0, so no
    /// rolling) until the sliding displacement has travelled (pi/2) r0 in total. Expected
    /// dissipation k_s xi_s,crit ((pi/2) r0 - xi_s,crit), the analogue of E_roll - k xi_c^2
    /// (docs/physics.md §1.7 "by analogy"; the first xi_s,crit of path loads the spring).
    #[test]
    fn sliding_path_dissipates_k_s_crit_times_path() {
        let c = Material::ice().constants().unwrap();
        let e = DVec3::X;
        let mut s = ContactState::fresh(e);
        let path = std::f64::consts::FRAC_PI_2 * c.r0_cm;
        let steps = 20_000;
        // |d zeta| = 2 r0 d theta for a common rotation d theta of both pointers.
        let step_rot = DQuat::from_rotation_z(path / (2.0 * c.r0_cm) / steps as f64);
        let mut diss = Dissipation::default();
        for _ in 0..steps {
            s.n_i = (step_rot * s.n_i).normalize();
            s.n_j = (step_rot * s.n_j).normalize();
            let d = s.apply_plastic_corrections(&c, e);
            diss.rolling_erg += d.rolling_erg;
            diss.sliding_erg += d.sliding_erg;
            diss.twisting_erg += d.twisting_erg;
        }
        let expected = c.k_s_dyn_cm * c.xi_s_crit_cm * (path - c.xi_s_crit_cm);
        let rel = (diss.sliding_erg - expected) / expected;
        eprintln!(
            "sliding path: {:e} erg vs {expected:e} erg ({rel:.1e}); rolling {:e}",
            diss.sliding_erg, diss.rolling_erg
        );
        assert!(
            rel.abs() < 2e-3,
            "sliding {} vs {expected}: {rel}",
            diss.sliding_erg
        );
        assert!(diss.rolling_erg.abs() < 1e-6 * expected);
        assert_eq!(diss.twisting_erg, 0.0);
    }

    /// Twisting analogue: relative spin pi/2 about e dissipates k_t phi_c (pi/2 - phi_c).
    #[test]
    fn twisting_quarter_turn_dissipates_k_t_crit_times_angle() {
        let c = Material::ice().constants().unwrap();
        let e = DVec3::Z;
        let mut s = ContactState::fresh(e);
        let steps = 20_000;
        let dphi = -std::f64::consts::FRAC_PI_2 / steps as f64;
        let rot = DQuat::from_axis_angle(e, dphi);
        let mut diss = Dissipation::default();
        for _ in 0..steps {
            // Spin about e leaves the pointers (along +-e) unchanged.
            s.n_i = (rot * s.n_i).normalize();
            s.twist_rad += dphi;
            let d = s.apply_plastic_corrections(&c, e);
            diss.rolling_erg += d.rolling_erg;
            diss.sliding_erg += d.sliding_erg;
            diss.twisting_erg += d.twisting_erg;
        }
        let phi_c = c.phi_t_crit_rad;
        let expected = c.k_t_erg * phi_c * (std::f64::consts::FRAC_PI_2 - phi_c);
        let rel = (diss.twisting_erg - expected) / expected;
        eprintln!(
            "twisting quarter turn: {:e} erg vs {expected:e} erg ({rel:.1e})",
            diss.twisting_erg
        );
        // Discrete excess per step: the sum of 1/2 k (phi^2 - phi_c^2) over steps gives
        // k phi_c path + O(dphi) relative.
        assert!(
            rel.abs() < 1e-3,
            "twisting {} vs {expected}: {rel}",
            diss.twisting_erg
        );
        assert_eq!(s.twist_rad, -phi_c);
        assert!(diss.rolling_erg == 0.0 && diss.sliding_erg == 0.0);
    }
}
