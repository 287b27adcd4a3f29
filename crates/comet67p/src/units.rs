//! Unit conversions at the crate's boundary. Internally everything is CGS; outputs use SI Pa
//! for pressures and um for radii, as their key names say.

/// 1 dyn cm^-2 = 0.1 Pa.
pub const PA_PER_DYN_CM2: f64 = 0.1;
/// 1 cm = 1e4 um.
pub const UM_PER_CM: f64 = 1e4;
/// 1 km = 1e5 cm.
pub const CM_PER_KM: f64 = 1e5;

/// dyn cm^-2 -> Pa.
pub fn dyn_cm2_to_pa(p_dyn_cm2: f64) -> f64 {
    p_dyn_cm2 * PA_PER_DYN_CM2
}

/// Pa -> dyn cm^-2.
pub fn pa_to_dyn_cm2(p_pa: f64) -> f64 {
    p_pa / PA_PER_DYN_CM2
}
