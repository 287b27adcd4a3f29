//! The periodic box's data: its side, rate and motion (moving images or affine, docs/physics.md
//! §3.1), and the one formula for image offsets and pair separations (`box_motion.rs` moves
//! the box).

use glam::DVec3;

use super::config::BoxMotion;

/// The periodic box, or open space (`periodic` false, side 0).
#[derive(Debug)]
pub(crate) struct PeriodicBox {
    pub(crate) periodic: bool,
    /// Side L (cm).
    pub(crate) side_cm: f64,
    /// dL/dt (cm/s); set to 0 when the box reaches `min_side_cm`.
    pub(crate) rate_cm_s: f64,
    pub(crate) box_motion: BoxMotion,
    /// 2 (2 r0 + skin): at most one image of a monomer within the cutoff.
    pub(crate) min_side_cm: f64,
}

impl PeriodicBox {
    /// Velocity of the image cell (1, 0, 0) relative to the home cell: dL/dt with moving
    /// images, 0 in the affine (peculiar-velocity) frame.
    #[inline]
    pub(crate) fn image_rate_cm_s(&self) -> f64 {
        match self.box_motion {
            BoxMotion::MovingImages => self.rate_cm_s,
            BoxMotion::Affine => 0.0,
        }
    }
}

/// The image offset `s` L of an image shift `s` (also `s` dL/dt with the rate for `side_cm`).
#[inline(always)]
pub(crate) fn shift_of<S: Into<f64> + Copy>(s: [S; 3], side_cm: f64) -> DVec3 {
    DVec3::new(s[0].into(), s[1].into(), s[2].into()) * side_cm
}

/// x_j + shift L - x_i with positions `pos` and box side `side_cm`: the one separation
/// formula of the engine (no shift arithmetic for the common unshifted pair).
#[inline(always)]
pub(crate) fn separation<S: Into<f64> + Copy + Default + PartialEq>(
    pos: &[DVec3],
    side_cm: f64,
    i: usize,
    j: usize,
    shift: [S; 3],
) -> DVec3 {
    if shift == [S::default(); 3] {
        pos[j] - pos[i]
    } else {
        pos[j] + shift_of(shift, side_cm) - pos[i]
    }
}
