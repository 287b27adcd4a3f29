//! The per-monomer arrays: positions, velocities, angular velocities, the summed pair loads
//! and the per-step scratch.

use glam::{DQuat, DVec3};

use super::memory::vec_bytes;

/// Per-monomer sums of the pair loads.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Load {
    pub(crate) force: DVec3,
    pub(crate) damping: DVec3,
    pub(crate) torque: DVec3,
}

/// Per-monomer scratch of one step that every run needs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scratch {
    /// Rotation of the monomer over the step.
    pub(crate) rot: DQuat,
    /// Displacement since the last pair-list rebuild.
    pub(crate) disp: DVec3,
}

impl Default for Scratch {
    fn default() -> Self {
        Self {
            rot: DQuat::IDENTITY,
            disp: DVec3::ZERO,
        }
    }
}

/// Per-monomer scratch of one step that only periodic or damped runs read; an open run
/// without damping neither reads nor writes it (24 bytes per monomer and step less traffic).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct StepAux {
    /// Wrap of this step: x_new = x_old + wrap L.
    pub(crate) wrap: [i8; 3],
    /// Work done against damping during this step's kicks (erg).
    pub(crate) damping_work: f64,
    /// Kinetic energy change from the velocity shift of a wrap (erg).
    pub(crate) wrap_ke: f64,
}

/// The per-monomer arrays, one entry per monomer each.
#[derive(Debug)]
pub(crate) struct Particles {
    /// Positions (cm); periodic positions lie in [0, L).
    pub(crate) pos: Vec<DVec3>,
    /// Velocities (cm/s).
    pub(crate) vel: Vec<DVec3>,
    /// Angular velocities (rad/s).
    pub(crate) omega: Vec<DVec3>,
    /// Sums of the pair loads of the last pair pass.
    pub(crate) load: Vec<Load>,
    pub(crate) scratch: Vec<Scratch>,
    pub(crate) aux: Vec<StepAux>,
}

impl Particles {
    /// The arrays of `pos.len()` monomers (the caller checked the lengths).
    pub(crate) fn new(pos: Vec<DVec3>, vel: Vec<DVec3>, omega: Vec<DVec3>) -> Self {
        let n = pos.len();
        Self {
            pos,
            vel,
            omega,
            load: vec![Load::default(); n],
            scratch: vec![Scratch::default(); n],
            aux: vec![StepAux::default(); n],
        }
    }

    /// Heap bytes of the arrays (capacities).
    pub(crate) fn heap_bytes(&self) -> usize {
        let Self {
            pos,
            vel,
            omega,
            load,
            scratch,
            aux,
        } = self;
        vec_bytes(pos)
            + vec_bytes(vel)
            + vec_bytes(omega)
            + vec_bytes(load)
            + vec_bytes(scratch)
            + vec_bytes(aux)
    }
}
