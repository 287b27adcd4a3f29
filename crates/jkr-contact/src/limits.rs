//! Physically derived limits of the run parameters, shared by every entry point (the engine,
//! the CLIs, aggregate-gen's preparation and the sweep's config validation). The derivations
//! are in docs/physics.md §2.1.

use glam::DVec3;

use crate::MaterialConstants;

/// Most contacts one monomer can hold: the kissing number of equal spheres.
pub const MAX_COORDINATION: f64 = 12.0;

/// Largest damping coefficient times the time step, k_n dt / t_c (docs/physics.md §2.1): the
/// damping of the relative velocities is an explicit Euler update with rate k_n lambda / t_c,
/// lambda <= 2 z_max the largest eigenvalue of the contact graph's Laplacian; it is stable
/// while k_n lambda dt / t_c <= 2, i.e. k_n dt / t_c <= 1 / z_max.
pub const MAX_K_N_DT_OVER_TC: f64 = 1.0 / MAX_COORDINATION;

/// Largest relative displacement of two monomers in one step, in r0 (docs/physics.md §2.1): a
/// contact's whole range (-delta_c .. 20 delta_0, about 0.2 r0 for ice) must take several steps.
pub const MAX_STEP_DISPLACEMENT_OVER_R0: f64 = 0.1;

/// A parameter outside its physically derived limit. Each names the value and the limit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    /// Damping above the integrator's stability limit.
    #[error(
        "damping coefficient k_n = {k_n} is out of range at dt = {dt_over_tc} t_c: allowed \
         0 <= k_n <= {max:.4} (= 1/(12 dt/t_c), the stability limit of the damped integrator, \
         docs/physics.md §2.1)"
    )]
    Damping {
        /// Requested coefficient.
        k_n: f64,
        /// Time step in t_c.
        dt_over_tc: f64,
        /// The limit.
        max: f64,
    },
    /// A speed that moves a monomer too far per step.
    #[error(
        "{name} = {value_cm_s} cm/s is out of range: allowed finite and <= {max_cm_s:.4e} cm/s \
         (a relative displacement of at most {MAX_STEP_DISPLACEMENT_OVER_R0} r0 per step at \
         dt = {dt_over_tc} t_c, docs/physics.md §2.1)"
    )]
    Speed {
        /// What the speed is.
        name: String,
        /// The offending speed.
        value_cm_s: f64,
        /// The limit.
        max_cm_s: f64,
        /// Time step in t_c.
        dt_over_tc: f64,
    },
    /// A derived value that is not finite (or not positive).
    #[error("{name} = {value} derived from the inputs is not a finite positive number: {hint}")]
    NonFinite {
        /// The derived quantity with its unit.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Which input to change.
        hint: &'static str,
    },
}

/// Largest accepted damping coefficient at time step `dt_over_tc` t_c.
pub fn max_k_n(dt_over_tc: f64) -> f64 {
    MAX_K_N_DT_OVER_TC / dt_over_tc
}

/// Checks `0 <= k_n <= max_k_n(dt_over_tc)` (finite).
pub fn check_damping(k_n: f64, dt_over_tc: f64) -> Result<(), LimitError> {
    let max = max_k_n(dt_over_tc);
    if k_n.is_finite() && k_n >= 0.0 && k_n <= max {
        return Ok(());
    }
    Err(LimitError::Damping {
        k_n,
        dt_over_tc,
        max,
    })
}

/// Largest relative speed of two monomers (cm/s) at time step `dt_over_tc` t_c.
pub fn max_relative_speed_cm_s(c: &MaterialConstants, dt_over_tc: f64) -> f64 {
    MAX_STEP_DISPLACEMENT_OVER_R0 * c.r0_cm / (dt_over_tc * c.t_c_s)
}

/// Checks a relative speed `v_cm_s` against [`max_relative_speed_cm_s`]; `name` says what it is.
pub fn check_relative_speed(
    name: &str,
    v_cm_s: f64,
    c: &MaterialConstants,
    dt_over_tc: f64,
) -> Result<(), LimitError> {
    let max_cm_s = max_relative_speed_cm_s(c, dt_over_tc);
    if v_cm_s.is_finite() && v_cm_s.abs() <= max_cm_s {
        return Ok(());
    }
    Err(LimitError::Speed {
        name: name.to_string(),
        value_cm_s: v_cm_s,
        max_cm_s,
        dt_over_tc,
    })
}

/// Checks the monomer speeds of a state: two monomers meet at up to twice the largest speed.
pub fn check_state_speeds(
    velocities_cm_s: &[DVec3],
    c: &MaterialConstants,
    dt_over_tc: f64,
) -> Result<(), LimitError> {
    let (k, v) = velocities_cm_s.iter().map(|v| v.length()).enumerate().fold(
        (0, 0.0f64),
        |(kb, vb), (k, v)| {
            if v > vb || v.is_nan() {
                (k, v)
            } else {
                (kb, vb)
            }
        },
    );
    check_relative_speed(
        &format!("twice the speed of monomer {k} (2 |v|)"),
        2.0 * v,
        c,
        dt_over_tc,
    )
}

/// Checks that a derived quantity is finite and > 0.
pub fn check_finite_positive(
    name: &'static str,
    value: f64,
    hint: &'static str,
) -> Result<(), LimitError> {
    if value.is_finite() && value > 0.0 {
        return Ok(());
    }
    Err(LimitError::NonFinite { name, value, hint })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Material;

    /// The limits at the engine's default dt = 0.05 t_c: k_n <= 1/(12 * 0.05) = 5/3, and for
    /// ice 0.1 r0 / (0.05 t_c) = 1e-6 cm / 9.6827e-12 s = 1.0328e5 cm/s (t_c from `constants`).
    #[test]
    fn limits_at_the_default_time_step() {
        assert!((max_k_n(0.05) - 5.0 / 3.0).abs() < 1e-12);
        assert!(check_damping(1.6, 0.05).is_ok());
        let e = check_damping(20.0, 0.05).unwrap_err().to_string();
        assert!(e.contains("k_n = 20") && e.contains("1.6667"), "{e}");
        assert!(check_damping(f64::NAN, 0.05).is_err());
        let c = Material::ice().constants().unwrap();
        let v = max_relative_speed_cm_s(&c, 0.05);
        assert!((v / 1.0328e5 - 1.0).abs() < 1e-4, "{v}");
        assert!(check_relative_speed("v0_cm_s", 2000.0, &c, 0.05).is_ok());
        let e = check_relative_speed("v0_cm_s", 5e6, &c, 0.05)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("v0_cm_s = 5000000") && e.contains("1.0328e5"),
            "{e}"
        );
        let fast = [DVec3::ZERO, DVec3::new(0.0, 6e4, 0.0)];
        let e = check_state_speeds(&fast, &c, 0.05).unwrap_err().to_string();
        assert!(e.contains("monomer 1"), "{e}");
    }
}
