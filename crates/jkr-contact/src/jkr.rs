//! The JKR normal interaction in normalised variables (docs/physics.md §1.2).
//!
//! With x = a/a0: delta/delta_0 = 3x^2 - 2x^(1/2), F_n/F_c = 4(x^3 - x^(3/2)) and the normal
//! potential U_n/(F_c delta_c) = 4 6^(1/3) [(4/5)x^5 - (4/3)x^(7/2) + (1/3)x^2], a primitive
//! of F_n along delta (F_n > 0 is repulsive).

/// Contact radius ratio at breaking, x = 6^(-2/3): d(delta)/dx = 0 there (end of the stable branch).
pub const X_BREAK: f64 = 0.302_853_432_138_69;
/// Contact radius ratio at creation (delta = 0 on the stable branch), x = (2/3)^(2/3).
pub const X_MAKE: f64 = 0.763_142_828_368_887_9;

/// delta/delta_0 as a function of x = a/a0.
#[inline]
pub fn delta_norm(x: f64) -> f64 {
    3.0 * x * x - 2.0 * x.sqrt()
}

/// F_n/F_c as a function of x = a/a0 (positive = repulsive).
#[inline]
pub fn force_norm(x: f64) -> f64 {
    4.0 * (x * x * x - x * x.sqrt())
}

/// U_n/(F_c delta_c) as a function of x = a/a0 (zero at x = 0).
#[inline]
pub fn potential_norm(x: f64) -> f64 {
    4.0 * 6f64.cbrt() * (0.8 * x.powi(5) - 4.0 / 3.0 * x.powi(3) * x.sqrt() + x * x / 3.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn branch_constants_are_their_closed_forms() {
        assert!((X_BREAK - 6f64.powf(-2.0 / 3.0)).abs() < 1e-15);
        assert!((X_MAKE - (2.0f64 / 3.0).powf(2.0 / 3.0)).abs() < 1e-15);
        // delta = 0 at creation; delta = -delta_c at breaking (delta_0/delta_c = 2 6^(1/3)/3).
        assert!(delta_norm(X_MAKE).abs() < 1e-15);
        let dc_over_d0 = 3.0 / (2.0 * 6f64.cbrt());
        assert!((delta_norm(X_BREAK) + dc_over_d0).abs() < 1e-13);
    }

    /// docs/physics.md §1.2: F = -(8/9) F_c at creation and -(5/9) F_c at breaking; F = 0 at x = 1.
    #[test]
    fn forces_at_the_branch_points() {
        assert!((force_norm(X_MAKE) + 8.0 / 9.0).abs() < 1e-14);
        assert!((force_norm(X_BREAK) + 5.0 / 9.0).abs() < 1e-14);
        assert_eq!(force_norm(1.0), 0.0);
    }

    /// dU/d(delta) = F: checked by central differences in x, chain rule through delta(x).
    #[test]
    fn potential_is_a_primitive_of_the_force() {
        let d0_over_dc = 2.0 * 6f64.cbrt() / 3.0;
        for &x in &[0.35, 0.6, 1.0, 1.7, 3.0] {
            let h = 1e-6;
            let du = potential_norm(x + h) - potential_norm(x - h);
            let dd = (delta_norm(x + h) - delta_norm(x - h)) * d0_over_dc;
            assert!((du / dd - force_norm(x)).abs() < 1e-7, "x = {x}");
        }
    }
}
