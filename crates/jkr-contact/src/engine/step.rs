//! Stepping: `step` and `run` and the passes of a step (first half kick and drift, the pair
//! phase with the rebuild test, second half kick, or both kicks fused without damping).

use glam::DVec3;

use super::config::BoxMotion;
use super::integrator::KickDrift;
use super::kernel::{pair_ctx, update_pairs, PairBlock, PairChunk};
use super::loads::pair_loads;
use super::parallel::{det_sum, par_pieces, PAR_MIN_ITEMS};
use super::particles::{Load, Scratch, StepAux};
use super::Engine;

/// Monomers per task of the per-monomer passes.
const MONOMER_CHUNK: usize = 512;
/// Pairs per task of the pair pass.
const PAIR_CHUNK: usize = 256;

/// The zipped per-monomer chunks of the first half kick.
type FirstHalfChunk<'a> = (
    (&'a mut [DVec3], &'a mut [DVec3]),
    (
        (&'a mut [DVec3], &'a [Load]),
        (&'a mut [Scratch], &'a mut [StepAux]),
    ),
);

/// The zipped per-monomer slices of the second half kick fused with the next step's first
/// half kick.
type FusedChunk<'a> = (
    (&'a mut [DVec3], &'a mut [DVec3]),
    (&'a mut [DVec3], (&'a mut [Scratch], &'a mut [StepAux])),
);

/// The zipped per-monomer chunks (with their chunk index) of the fused accumulation and
/// second half kick.
type SecondHalfChunk<'a> = (
    (&'a mut [DVec3], &'a mut [DVec3]),
    (&'a mut [Load], &'a mut [StepAux]),
);

impl Engine {
    /// Advances by one time step (velocity Verlet for translation and rotation).
    pub fn step(&mut self) {
        let (p, side_old) = self.kick_params();
        let max_disp2 = self.first_half_pass(&p);
        self.pair_phase(&p, side_old, max_disp2);
        self.second_half_pass(&p);
        self.finish_step();
    }

    /// Advances by `n` steps. The same arithmetic as `n` calls of [`Self::step`] (the results
    /// are bit-identical); without damping (k_n = 0) the second half kick of each step and the
    /// first half kick of the next run as one pass over the monomers (one read of their state
    /// and one parallel region fewer per step).
    pub fn run(&mut self, n: u64) {
        if n == 0 {
            return;
        }
        if self.damping_g_s > 0.0 {
            // The damping work of each kick is summed between the two kicks: separate passes.
            for _ in 0..n {
                self.step();
            }
            return;
        }
        // One thread in open space: the pair pass and the kicks interleaved per block of
        // monomers (same arithmetic, same order; see `pipelined_pair_and_kick_pass`).
        let pipeline = !self.pbox.periodic
            && (rayon::current_num_threads() == 1
                || !(self.parallel_pairs() || self.parallel_particles()));
        let (mut p, mut side_old) = self.kick_params();
        let mut max_disp2 = self.first_half_pass(&p);
        // Whether the last pipelined pass found the contacts that break in this step.
        let mut predicted = false;
        for k in 0..n {
            // The pipelined pass runs the pair pass itself (open box: no boundary term).
            if pipeline {
                self.pair_phase_prologue(&p, max_disp2);
                // A pass with the ring needs the last loads of the contacts that break: found
                // by the pass before, or else now (the pass before kept every pair's loads).
                let ring = k + 1 < n && !self.pipe.ring.is_empty();
                if ring && !predicted {
                    self.save_breaking_loads();
                }
                predicted = ring;
            } else {
                self.pair_phase(&p, side_old, max_disp2);
            }
            if k + 1 == n {
                // The last step stores its sums for the next call's first half kick.
                if pipeline {
                    self.pipelined_pair_and_kick_pass(&p, None);
                } else {
                    self.second_half_pass(&p);
                }
                self.finish_step();
                break;
            }
            // The next step's box update and kick parameters read only the side and rate,
            // which the pair pass and the second half kick do not touch.
            let (p_next, side_next) = self.kick_params();
            max_disp2 = if pipeline {
                self.pipelined_pair_and_kick_pass(&p, Some(&p_next))
            } else {
                self.fused_kick_pass(&p, &p_next)
            };
            (p, side_old) = (p_next, side_next);
            self.finish_step();
        }
    }

    /// The box update of the coming step and its kick parameters; returns them with the side
    /// before the step. Sets `rate_cm_s` to 0 when the box reaches its minimum side.
    pub(crate) fn kick_params(&mut self) -> (KickDrift, f64) {
        let dt = self.config.dt_s;
        let side_old = self.pbox.side_cm;
        let mut side_new = self.pbox.side_cm;
        if self.pbox.periodic && self.pbox.rate_cm_s != 0.0 {
            side_new = self.pbox.side_cm + self.pbox.rate_cm_s * dt;
            if side_new < self.pbox.min_side_cm {
                // The box cannot shrink below two cutoffs (at most one image per pair).
                side_new = self.pbox.min_side_cm;
                self.pbox.rate_cm_s = 0.0;
            }
        }
        let p = KickDrift {
            dt_s: dt,
            inv_m: 1.0 / self.c.m0_g,
            inv_i: 1.0 / self.c.i0_g_cm2,
            m0_g: self.c.m0_g,
            damping: self.damping_g_s > 0.0,
            periodic: self.pbox.periodic,
            side_cm: side_new,
            rate_cm_s: self.pbox.image_rate_cm_s(),
            scale: if self.pbox.box_motion == BoxMotion::Affine && side_new != side_old {
                side_new / side_old
            } else {
                1.0
            },
        };
        (p, side_old)
    }

    /// First half kick, drift, rotation of this step, wraps; returns the largest squared
    /// displacement since the last rebuild (max is exact in any order). Fixed chunks with
    /// a plain loop inside (less iterator overhead per monomer than a zipped par_iter).
    pub(crate) fn first_half_pass(&mut self, p: &KickDrift) -> f64 {
        let body = |((x, v), ((w, l), (s, a))): FirstHalfChunk| {
            let mut m = 0.0f64;
            for ((x, v), ((w, l), (s, a))) in x.iter_mut().zip(v.iter_mut()).zip(
                w.iter_mut()
                    .zip(l.iter())
                    .zip(s.iter_mut().zip(a.iter_mut())),
            ) {
                p.first_half(x, v, w, l, s, a);
                m = m.max(s.disp.length_squared());
            }
            m
        };
        let (par, n) = (self.parallel_particles(), self.particles.pos.len());
        let data = (
            (&mut self.particles.pos[..], &mut self.particles.vel[..]),
            (
                (&mut self.particles.omega[..], &self.particles.load[..]),
                (&mut self.particles.scratch[..], &mut self.particles.aux[..]),
            ),
        );
        if par {
            par_pieces(data, n, MONOMER_CHUNK, &|_, d| body(d), &f64::max)
        } else {
            body(data)
        }
    }

    /// The middle of a step after the drift: the new side, wraps, the rebuild test, the
    /// pair pass and the boundary term of a moving box.
    pub(crate) fn pair_phase(&mut self, p: &KickDrift, side_old: f64, max_disp2: f64) {
        let dt = self.config.dt_s;
        let side_new = p.side_cm;
        self.pair_phase_prologue(p, max_disp2);
        self.pair_pass(dt);
        if self.pbox.periodic && side_new != side_old {
            // d(KE + U)/dt = G dL/dt with G = dU/dL at fixed coordinates (`sum_boundary`),
            // integrated with the trapezoidal rule over the step. (Reads the pair loads and
            // positions only, which the second half kick does not change.)
            let g_new = self.sum_boundary();
            self.tally.boundary_work_erg +=
                0.5 * (self.tally.boundary_sum + g_new) * (side_new - side_old);
            self.tally.boundary_sum = g_new;
        }
    }

    /// The start of a step's middle: the new side, wraps and the rebuild test.
    pub(crate) fn pair_phase_prologue(&mut self, p: &KickDrift, max_disp2: f64) {
        let side_new = p.side_cm;
        self.pbox.side_cm = side_new;
        let any_wrap = self.pbox.periodic && self.particles.aux.iter().any(|s| s.wrap != [0; 3]);
        if any_wrap {
            let sc = &self.particles.aux;
            for q in &mut self.list.pairs {
                let (wi, wj) = (sc[q.i as usize].wrap, sc[q.j as usize].wrap);
                for a in 0..3 {
                    q.shift[a] += wi[a] - wj[a];
                }
            }
            let par = self.parallel_particles();
            self.tally.boundary_work_erg +=
                det_sum(&self.particles.aux, &mut self.tally.chunk_sums, par, |s| {
                    s.wrap_ke
                });
        }
        // Rebuild when a pair may have closed by more than the skin: 2 max|disp| plus the box
        // term. Moving images: an image pair closes by up to sqrt(3)|dL|. Affine: a pair
        // beyond the cutoff c at the rebuild is now at >= S c - 2 max|disp| with
        // S = L / L_rebuild, so the box term is |1 - S| c (about L / c times smaller).
        let box_drift = match self.pbox.box_motion {
            BoxMotion::MovingImages => {
                3f64.sqrt() * (self.pbox.side_cm - self.list.side_at_rebuild_cm).abs()
            }
            BoxMotion::Affine => {
                (1.0 - self.pbox.side_cm / self.list.side_at_rebuild_cm).abs() * self.list.cutoff_cm
            }
        };
        if 2.0 * max_disp2.sqrt() + box_drift > self.list.skin_cm {
            self.rebuild_pair_list();
        }
    }

    /// The pair pass: pointer rotation, twist, plastic corrections, make/break, loads.
    pub(crate) fn pair_pass(&mut self, dt: f64) {
        let ctx = pair_ctx!(self, dt);
        let pass = |chunk: PairChunk| update_pairs(&ctx, &mut PairBlock::new(), chunk);
        let n = self.list.pairs.len();
        let data = (
            (&mut self.list.pairs[..], &mut self.list.load[..]),
            (&mut self.list.damping[..], &mut self.list.dissipated[..]),
        );
        if n >= PAR_MIN_ITEMS {
            par_pieces(data, n, PAIR_CHUNK, &|_, d| pass(d), &|(), ()| ());
        } else {
            pass(data);
        }
    }

    /// Per-monomer sums of the pair loads in CSR order, fused with the second half kick; the
    /// damping work of the step.
    pub(crate) fn second_half_pass(&mut self, p: &KickDrift) {
        let sums = pair_loads!(self);
        let body2 = |k0: usize, ((v, w), (l, a)): SecondHalfChunk| {
            for (k, ((v, w), (l, a))) in v
                .iter_mut()
                .zip(w.iter_mut())
                .zip(l.iter_mut().zip(a.iter_mut()))
                .enumerate()
            {
                let k = k0 + k;
                let (sum, imp, ang) = if p.damping {
                    sums.monomer_sum::<true, false>(k)
                } else {
                    sums.monomer_sum::<false, false>(k)
                };
                *l = sum;
                p.second_half(v, w, l, imp, ang, a);
            }
        };
        let (par, n) = (self.parallel_particles(), self.particles.vel.len());
        let data = (
            (&mut self.particles.vel[..], &mut self.particles.omega[..]),
            (&mut self.particles.load[..], &mut self.particles.aux[..]),
        );
        if par {
            par_pieces(data, n, MONOMER_CHUNK, &body2, &|(), ()| ());
        } else {
            body2(0, data);
        }
        if p.damping {
            let par = self.parallel_particles();
            self.tally.damping_erg +=
                det_sum(&self.particles.aux, &mut self.tally.chunk_sums, par, |s| {
                    s.damping_work
                });
        }
    }

    /// Without damping: the second half kick of this step (`p`) and the first half kick of
    /// the next (`next`) per monomer in one pass, the same operations in the same order as
    /// [`Self::second_half_pass`] then [`Self::first_half_pass`]; returns the next step's
    /// largest squared displacement.
    pub(crate) fn fused_kick_pass(&mut self, p: &KickDrift, next: &KickDrift) -> f64 {
        debug_assert!(!p.damping && !next.damping);
        let sums = pair_loads!(self);
        // The per-monomer sums are used by both kicks right away and not stored: the last step
        // of `run` stores them for the next call (`second_half_pass`, or the pipelined pass
        // without a next step).
        let body = |k0: usize, ((x, v), (w, (s, a))): FusedChunk| {
            let mut m = 0.0f64;
            for (k, ((x, v), (w, (s, a)))) in x
                .iter_mut()
                .zip(v.iter_mut())
                .zip(w.iter_mut().zip(s.iter_mut().zip(a.iter_mut())))
                .enumerate()
            {
                let k = k0 + k;
                let (sum, imp, ang) = sums.monomer_sum::<false, false>(k);
                p.second_half(v, w, &sum, imp, ang, a);
                next.first_half(x, v, w, &sum, s, a);
                m = m.max(s.disp.length_squared());
            }
            m
        };
        let (par, n) = (self.parallel_particles(), self.particles.pos.len());
        let data = (
            (&mut self.particles.pos[..], &mut self.particles.vel[..]),
            (
                &mut self.particles.omega[..],
                (&mut self.particles.scratch[..], &mut self.particles.aux[..]),
            ),
        );
        if par {
            par_pieces(data, n, MONOMER_CHUNK, &body, &f64::max)
        } else {
            body(0, data)
        }
    }

    pub(crate) fn finish_step(&mut self) {
        self.count.time_s += self.config.dt_s;
        self.count.steps += 1;
    }
}
