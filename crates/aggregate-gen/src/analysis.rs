//! Structure measurements of any aggregate (issue 3 §5): counts, coordination, radius of
//! gyration, characteristic radius, filling factor and the BCCA fractal dimension.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::bcca::radius_of_gyration;
use crate::format::{Aggregate, GrowthLevel};

/// Smallest cluster size used in the fractal-dimension fit: below it the clusters are too
/// few monomers for a power law (a dimer has a_g = r0 exactly).
pub const FRACTAL_FIT_MIN_MONOMERS: u64 = 16;

/// What `aggregate-gen info --json` prints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AggregateInfo {
    /// Number of monomers N.
    pub monomers: usize,
    /// Number of contacts.
    pub contacts: usize,
    /// Mean coordination number 2 contacts / N.
    pub mean_coordination: f64,
    /// Radius of gyration a_g of the monomer centres about their centre of mass (cm).
    /// For a periodic aggregate this is of the stored (wrapped) positions, so only indicative.
    pub radius_of_gyration_cm: f64,
    /// 3-D characteristic radius a_c = sqrt(5/3) a_g (cm): the radius of the uniform sphere
    /// with the same a_g.
    pub characteristic_radius_cm: f64,
    /// Filling factor: N v0 / L^3 in a periodic box, N (r0 / a_c)^3 for an open aggregate.
    pub filling_factor: f64,
    /// How `filling_factor` was computed: `"box"` or `"characteristic_radius"`.
    pub filling_factor_method: String,
    /// Fractal dimension from the BCCA growth history (only for BCCA output).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub fractal_dimension: Option<f64>,
    /// Periodic box side (cm), if any.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub box_side_cm: Option<f64>,
}

impl Aggregate {
    /// Every structure measurement of issue 3 §5.
    pub fn info(&self) -> AggregateInfo {
        let n = self.monomers();
        let r0 = self.material.r0_cm;
        let a_g = if n == 0 {
            0.0
        } else {
            radius_of_gyration(self.state.positions_cm.iter().copied())
        };
        let a_c = (5.0f64 / 3.0).sqrt() * a_g;
        let (filling_factor, method) = match self.box_side_cm {
            Some(l) => (n as f64 * 4.0 / 3.0 * PI * r0.powi(3) / l.powi(3), "box"),
            None if a_c > 0.0 => (n as f64 * (r0 / a_c).powi(3), "characteristic_radius"),
            None => (1.0, "characteristic_radius"),
        };
        AggregateInfo {
            monomers: n,
            contacts: self.state.contacts.len(),
            mean_coordination: if n == 0 {
                0.0
            } else {
                2.0 * self.state.contacts.len() as f64 / n as f64
            },
            radius_of_gyration_cm: a_g,
            characteristic_radius_cm: a_c,
            filling_factor,
            filling_factor_method: method.into(),
            fractal_dimension: self
                .bcca_growth
                .as_deref()
                .and_then(|g| fractal_fit(g, r0))
                .map(|f| f.dimension),
            box_side_cm: self.box_side_cm,
        }
    }
}

/// Power-law fit n = k_f (a_g / r0)^D_f over the growth levels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FractalFit {
    /// Fractal dimension D_f.
    pub dimension: f64,
    /// Prefactor k_f.
    pub prefactor: f64,
    /// Number of levels used.
    pub levels: usize,
}

/// Fits log a_g = (1/D_f) log n + c by least squares over the levels with
/// n >= [`FRACTAL_FIT_MIN_MONOMERS`] (docs/physics.md §4: the slope is 1/D_f). a_g is the noisy
/// variable and n is exact, hence this regression direction. `None` with fewer than 2 levels.
pub fn fractal_fit(levels: &[GrowthLevel], r0_cm: f64) -> Option<FractalFit> {
    let pts: Vec<(f64, f64)> = levels
        .iter()
        .filter(|l| l.monomers_per_cluster >= FRACTAL_FIT_MIN_MONOMERS)
        .map(|l| {
            (
                (l.monomers_per_cluster as f64).ln(),
                (l.radius_of_gyration_mean_cm / r0_cm).ln(),
            )
        })
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let m = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mx, my) = (sx / m, sy / m);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    // log(a_g/r0) = slope log n + intercept  =>  n = exp(-intercept/slope) (a_g/r0)^(1/slope)
    Some(FractalFit {
        dimension: 1.0 / slope,
        prefactor: (-intercept / slope).exp(),
        levels: pts.len(),
    })
}
