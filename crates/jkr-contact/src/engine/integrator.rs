//! Velocity Verlet for translation and rotation: the per-monomer half kicks with the drift,
//! rotation and wraps, and the rotation of the contact pointers fixed in the bodies.

use glam::{DQuat, DVec3};

use super::particles::{Load, Scratch, StepAux};

/// Unit quaternion of the rotation by the vector `phi` (angle |phi| about phi/|phi|).
/// Per-step angles are tiny (|omega| dt ~ 1e-4), so sin and cos of the half angle come from
/// their Taylor series, exact to rounding below |phi|/2 = 1e-3 (first omitted terms
/// ~h^8/9! < 1e-29); larger angles use sin/cos.
#[inline(always)]
fn rotation_quat(phi: DVec3) -> DQuat {
    let h2 = 0.25 * phi.length_squared();
    if h2 < 1e-6 {
        // Reciprocal constants: the terms they scale are below 1e-6 of the result.
        let sin_over_h =
            1.0 - h2 * (1.0 / 6.0) * (1.0 - h2 * (1.0 / 20.0) * (1.0 - h2 * (1.0 / 42.0)));
        let cos_h = 1.0 - h2 * 0.5 * (1.0 - h2 * (1.0 / 12.0) * (1.0 - h2 * (1.0 / 30.0)));
        let v = (0.5 * sin_over_h) * phi;
        DQuat::from_xyzw(v.x, v.y, v.z, cos_h)
    } else {
        DQuat::from_scaled_axis(phi)
    }
}

/// Parameters of the per-monomer half kicks.
pub(crate) struct KickDrift {
    pub(crate) dt_s: f64,
    pub(crate) inv_m: f64,
    pub(crate) inv_i: f64,
    pub(crate) m0_g: f64,
    pub(crate) damping: bool,
    pub(crate) periodic: bool,
    pub(crate) side_cm: f64,
    pub(crate) rate_cm_s: f64,
    /// Affine rescaling of this step, L(t+dt) / L(t) (1 with moving images).
    pub(crate) scale: f64,
}

impl KickDrift {
    /// v(t+dt/2), omega(t+dt/2), x(t+dt), the rotation over the step, and the wrap.
    #[inline(always)]
    pub(crate) fn first_half(
        &self,
        x: &mut DVec3,
        v: &mut DVec3,
        w: &mut DVec3,
        l: &Load,
        s: &mut Scratch,
        a: &mut StepAux,
    ) {
        let h = 0.5 * self.dt_s;
        let v0 = *v;
        *v += (h * self.inv_m) * (l.force + l.damping);
        // Exact work of the damping force in this kick: F_d . (v0 + v1)/2 * dt/2.
        if self.damping {
            a.damping_work = -0.5 * h * l.damping.dot(v0 + *v);
        } else if self.periodic {
            a.damping_work = 0.0;
        }
        *w += (h * self.inv_i) * l.torque;
        let dx = self.dt_s * *v;
        *x += dx;
        // The affine part is left out of `disp`: it changes a pair separation by at most
        // |1 - scale| |r_ij| < |dL|, which the rebuild test already covers with sqrt(3) |dL|.
        if self.scale != 1.0 {
            *x *= self.scale;
        }
        s.disp += dx;
        s.rot = rotation_quat(self.dt_s * *w);
        if self.damping || self.periodic {
            a.wrap = [0; 3];
            a.wrap_ke = 0.0;
        }
        if self.periodic {
            let aux = a;
            let l_new = self.side_cm;
            let before = *v;
            for a in 0..3 {
                // Leaving through a face: replaced by its image, which sits at x -+ L and
                // moves with v -+ dL/dt (docs/physics.md §3.1 option A).
                if x[a] >= l_new {
                    x[a] -= l_new;
                    v[a] -= self.rate_cm_s;
                    aux.wrap[a] = -1;
                } else if x[a] < 0.0 {
                    x[a] += l_new;
                    if x[a] >= l_new {
                        x[a] = 0.0;
                    }
                    v[a] += self.rate_cm_s;
                    aux.wrap[a] = 1;
                }
            }
            if aux.wrap != [0; 3] {
                aux.wrap_ke = 0.5 * self.m0_g * (v.length_squared() - before.length_squared());
            }
        }
    }

    /// v(t+dt), omega(t+dt), with the event impulses `imp` and `ang` of this step.
    #[inline(always)]
    pub(crate) fn second_half(
        &self,
        v: &mut DVec3,
        w: &mut DVec3,
        l: &Load,
        imp: DVec3,
        ang: DVec3,
        a: &mut StepAux,
    ) {
        let h = 0.5 * self.dt_s;
        let v0 = *v;
        *v += (h * self.inv_m) * (l.force + l.damping);
        if self.damping {
            a.damping_work -= 0.5 * h * l.damping.dot(v0 + *v);
        }
        *w += (h * self.inv_i) * l.torque;
        if imp != DVec3::ZERO || ang != DVec3::ZERO {
            *v += self.inv_m * imp;
            *w += self.inv_i * ang;
        }
    }
}

/// A unit pointer rotated by the unit quaternion `q` (v + 2w (b x v) + 2 b x (b x v)) and
/// renormalised to first order, n (3 - |n|^2)/2: an error |n|^2 - 1 = d becomes O(d^2), as
/// exact as a square root for the d ~ eps of a rotation. Branch-free, so the block's rotation
/// loop vectorises (6 % of the step against a fallback to `normalize` beyond |d| = 1e-8,
/// which never ran: every pointer is unit to rounding, because fresh pointers are unit
/// vectors, plastic corrections normalise, and `normalised_records` normalises records off by
/// more than 1e-8).
#[inline(always)]
pub(crate) fn rotate_pointer(q: DQuat, v: DVec3) -> DVec3 {
    let b = DVec3::new(q.x, q.y, q.z);
    let t = 2.0 * b.cross(v);
    let w = v + q.w * t + b.cross(t);
    w * (1.5 - 0.5 * w.length_squared())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The series quaternion agrees with glam's sin/cos construction to rounding.
    #[test]
    fn rotation_quat_matches_axis_angle() {
        for &t in &[0.0, 1e-12, 1e-6, 1e-4, 1.9e-3, 2.1e-3, 0.3] {
            let phi = DVec3::new(0.3, -0.8, 0.52).normalize() * t;
            let a = rotation_quat(phi);
            let b = DQuat::from_scaled_axis(phi);
            assert!((a - b).length() < 4e-16, "t = {t}: {a} vs {b}");
            assert!((a.length() - 1.0).abs() < 4e-16);
        }
    }
}
