//! The periodic box's motion: setting its side and rate, the image rates, the boundary
//! term dU/dL and the box's step.

use super::config::{BoxMotion, EngineError};
use super::parallel::SUM_CHUNK;
use super::periodic::{separation, shift_of};
use super::Engine;
use glam::DVec3;
use rayon::prelude::*;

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
    /// the images move with v_j + n dL/dt (docs/physics.md §3.1 option A); with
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

    /// Selects how a changing box moves the monomers (docs/physics.md §3.1 options A and B).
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
