//! The contact record stored in aggregate files.
//!
//! Shape agreed in docs/architecture.md (`jkr_contact::engine::ContactRecord`). Until the engine
//! lands this is a local twin with the same field names and JSON shape; it is replaced by a
//! re-export of the engine's type as soon as that exists.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// One contact with its full history (physics.md §1.3): the pair `i < j`, the periodic image
/// cell of `j` as seen from `i` (the partner sits at `x_j + shift * L`), the lab-frame contact
/// pointers of both ends and the accumulated twisting angle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactRecord {
    /// First monomer (the smaller index).
    pub i: usize,
    /// Second monomer.
    pub j: usize,
    /// Periodic image cell of `j` seen from `i`; zero in an open system.
    pub shift: [i32; 3],
    /// Unit vector from the centre of `i` to the contact point (lab frame).
    pub n_i: DVec3,
    /// Unit vector from the centre of `j` to the contact point (lab frame).
    pub n_j: DVec3,
    /// Accumulated twisting angle (rad).
    pub twist_rad: f64,
}

impl ContactRecord {
    /// A fresh contact between `i` and the image of `j` at `x_j + shift L`: pointers along the
    /// centre line, no twist (physics.md §1.3). `e_ij` is the unit vector from `i` to `j`.
    pub fn fresh(i: usize, j: usize, shift: [i32; 3], e_ij: DVec3) -> Self {
        debug_assert!(i < j);
        Self {
            i,
            j,
            shift,
            n_i: e_ij,
            n_j: -e_ij,
            twist_rad: 0.0,
        }
    }
}
