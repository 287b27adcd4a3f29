//! The periodic box: its side, rate and motion (moving images or affine, physics.md §3.1),
//! image offsets and pair separations, and the boundary term dU/dL.

use glam::DVec3;
use rayon::prelude::*;

use super::config::{BoxMotion, EngineError};
use super::parallel::SUM_CHUNK;
use super::Engine;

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

impl Engine {
    pub(crate) fn sum_boundary(&mut self) -> f64 {
        if !self.pbox.periodic {
            return 0.0;
        }
        // G = dU/dL at fixed monomer coordinates, in fixed chunks of the pair list. Moving
        // images: only image contacts depend on L, r_ij = x_j + n L - x_i, so
        // G = sum force_i . n. Affine: every separation scales with L, so
        // G = sum force_i . r_ij / L (first order in dL; pair directions do not change).
        let (pairs, loads, pos) = (&self.list.pairs, &self.list.load, &self.particles.pos);
        let affine = self.pbox.box_motion == BoxMotion::Affine;
        let side = self.pbox.side_cm;
        let chunks = pairs.len().div_ceil(SUM_CHUNK);
        if self.tally.chunk_sums.len() < chunks {
            self.tally.chunk_sums.resize(chunks, 0.0);
        }
        let chunk_sum = |(k, s): (usize, &mut f64)| {
            let r = k * SUM_CHUNK..((k + 1) * SUM_CHUNK).min(pairs.len());
            *s = pairs[r.clone()]
                .iter()
                .zip(&loads[r])
                .map(|(p, q)| {
                    if !p.in_contact {
                        0.0
                    } else if affine {
                        let (i, j) = (p.i as usize, p.j as usize);
                        q.force_i.dot(separation(pos, side, i, j, p.shift)) / side
                    } else if p.shift != [0; 3] {
                        q.force_i.dot(shift_of(p.shift, 1.0))
                    } else {
                        0.0
                    }
                })
                .sum::<f64>();
        };
        let par = self.parallel_pairs();
        let sums = &mut self.tally.chunk_sums[..chunks];
        if par {
            sums.par_iter_mut().enumerate().for_each(chunk_sum);
        } else {
            sums.iter_mut().enumerate().for_each(chunk_sum);
        }
        sums.iter().sum()
    }

    /// Periodic box side L (cm), `None` for open boundaries.
    pub fn box_side_cm(&self) -> Option<f64> {
        self.pbox.periodic.then_some(self.pbox.side_cm)
    }

    /// Current box rate dL/dt (cm/s), 0 for open boundaries.
    pub fn box_rate_cm_s(&self) -> f64 {
        self.pbox.rate_cm_s
    }

    /// Sets the periodic box side and its rate of change dL/dt; the side then evolves
    /// linearly, L += rate dt per step, until set again. With [`BoxMotion::MovingImages`]
    /// the images move with v_j + n dL/dt (physics.md §3.1 option A); with
    /// [`BoxMotion::Affine`] the coordinates scale with the box (option B, also for a jump).
    /// A jump of the side (side_cm != current side) is allowed; its work is booked to first
    /// order as G (L_new - L_old), G = dU/dL at fixed coordinates. Prefer calling with the
    /// current side and a new rate. The side stops shrinking at 2 (2 r0 + skin).
    pub fn set_box_side(&mut self, side_cm: f64, rate_cm_s: f64) -> Result<(), EngineError> {
        if !self.pbox.periodic {
            return Err(EngineError::NotPeriodic);
        }
        if !(side_cm.is_finite() && side_cm >= self.pbox.min_side_cm) {
            return Err(EngineError::BoxSide {
                side_cm,
                min_cm: self.pbox.min_side_cm,
            });
        }
        if !rate_cm_s.is_finite() {
            return Err(EngineError::BoxRate { rate_cm_s });
        }
        // G = dU/dL at the current loads: tracked by `step` while the side moves (the value
        // of the last step is current), recomputed after steps at a fixed side.
        if self.pbox.rate_cm_s == 0.0 {
            self.tally.boundary_sum = self.sum_boundary();
        }
        self.pbox.rate_cm_s = rate_cm_s;
        if side_cm == self.pbox.side_cm {
            return Ok(());
        }
        self.tally.boundary_work_erg += self.tally.boundary_sum * (side_cm - self.pbox.side_cm);
        if self.pbox.box_motion == BoxMotion::Affine {
            // Every coordinate scales with the box, nothing wraps.
            let scale = side_cm / self.pbox.side_cm;
            let top = side_cm * (1.0 - f64::EPSILON);
            for x in &mut self.particles.pos {
                *x = (*x * scale).clamp(DVec3::ZERO, DVec3::splat(top));
            }
        } else {
            // Keep positions in [0, L): wrap (velocity shifted to the image's, KE change booked
            // as boundary work) and re-express the pair shifts.
            for (x, (v, s)) in self.particles.pos.iter_mut().zip(
                self.particles
                    .vel
                    .iter_mut()
                    .zip(self.particles.aux.iter_mut()),
            ) {
                s.wrap = [0; 3];
                let before = *v;
                for a in 0..3 {
                    let f = (x[a] / side_cm).floor();
                    if f != 0.0 {
                        x[a] = (x[a] - f * side_cm).clamp(0.0, side_cm * (1.0 - f64::EPSILON));
                        v[a] -= f * rate_cm_s;
                        s.wrap[a] = -(f as i8);
                    }
                }
                self.tally.boundary_work_erg +=
                    0.5 * self.c.m0_g * (v.length_squared() - before.length_squared());
            }
            let sc = &self.particles.aux;
            for q in &mut self.list.pairs {
                let (wi, wj) = (sc[q.i as usize].wrap, sc[q.j as usize].wrap);
                for a in 0..3 {
                    q.shift[a] += wi[a] - wj[a];
                }
            }
        }
        self.pbox.side_cm = side_cm;
        self.rebuild_pair_list();
        self.evaluate_initial_loads();
        Ok(())
    }

    /// How a changing box moves the monomers ([`BoxMotion`]); moving images by default.
    pub fn box_motion(&self) -> BoxMotion {
        self.pbox.box_motion
    }

    /// Selects how a changing box moves the monomers (physics.md §3.1 options A and B).
    /// Periodic engines only.
    pub fn set_box_motion(&mut self, motion: BoxMotion) -> Result<(), EngineError> {
        if !self.pbox.periodic {
            return Err(EngineError::NotPeriodic);
        }
        self.pbox.box_motion = motion;
        // dU/dL differs between the two motions.
        self.tally.boundary_sum = self.sum_boundary();
        Ok(())
    }
}
