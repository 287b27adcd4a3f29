//! The paper's headline numbers, recomputed: per composition and per T_agg (paper Section 5).

use serde::{Deserialize, Serialize};

use crate::error::CometError;
use crate::gravity::diameter_for_central_pressure_km;
use crate::inversion::Inversion;
use crate::params::CometParams;
use crate::pebble::PebbleComposition;
use crate::units::pa_to_dyn_cm2;

/// Points of the phi_p grid on which the summary looks for the largest r_bounce.
const R_BOUNCE_GRID_POINTS: usize = 257;

/// What one T_agg gives for one composition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TAggSummary {
    /// The comet tensile strength (Pa).
    pub t_agg_pa: f64,
    /// a/r_p at phi_p_cap (its smallest value over the evaluated phi_p range).
    pub a_over_rp_at_phi_p_cap: f64,
    /// a/r_p at phi_p_min (its largest value).
    pub a_over_rp_at_phi_p_min: f64,
    /// v0 at phi_p_min (cm/s).
    pub v0_cm_s_at_phi_p_min: f64,
    /// v0 at phi_p_cap (cm/s).
    pub v0_cm_s_at_phi_p_cap: f64,
    /// The largest phi_p with v0 below the threshold (`phi_p_cap` when v0 stays below it over the
    /// whole range; `null` when it never does).
    pub phi_p_max_v0_below_threshold: Option<f64>,
    /// The phi_p where P_comp = P_c,p (root-found); below it self-gravity exceeds the static
    /// strength. `null`: P_comp > P_c,p at every allowed phi_p.
    pub phi_p_p_comp_equals_p_cp: Option<f64>,
    /// The largest r_bounce over [phi_p_min, phi_p_cap] (um).
    pub r_bounce_max_um: f64,
    /// Where that largest r_bounce is.
    pub r_bounce_max_at_phi_p: f64,
}

/// The summary of one composition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompositionSummary {
    /// `ice` or `silicate`.
    pub material: String,
    /// Material density rho_0 in Eq. 21 (g/cm^3).
    pub rho0_g_cm3: f64,
    /// Density in the contact model's monomer mass m0 (g/cm^3).
    pub m0_density_g_cm3: f64,
    /// Density converting m_bounce to r_bounce (g/cm^3).
    pub r_bounce_density_g_cm3: f64,
    /// Lower bound of phi_p (Eq. 21).
    pub phi_p_min: f64,
    /// Upper bound of phi_p (Eq. 21): phi_max.
    pub phi_p_max: f64,
    /// Upper end of the evaluated range (v0 cap).
    pub phi_p_cap: f64,
    /// Smallest a/r_p over the T_agg and [phi_p_min, phi_p_cap] ranges.
    pub a_over_rp_min: f64,
    /// Largest a/r_p over the same ranges.
    pub a_over_rp_max: f64,
    /// Central pressure of the comet (Pa), Eq. 24.
    pub p_c_pa: f64,
    /// The threshold v0 is compared with (cm/s).
    pub v0_threshold_cm_s: f64,
    /// The largest phi_p with v0 below the threshold for every T_agg in the range (the smaller
    /// of the two ends', since v0 rises with T_agg).
    pub phi_p_max_v0_below_threshold: Option<f64>,
    /// The largest r_bounce over phi_p >= phi_p_min and the T_agg range (um).
    pub r_bounce_max_um: f64,
    /// The phi_p of that largest r_bounce.
    pub r_bounce_max_at_phi_p: f64,
    /// The T_agg of that largest r_bounce (Pa).
    pub r_bounce_max_at_t_agg_pa: f64,
    /// Per T_agg (the two ends of the range).
    pub per_t_agg: Vec<TAggSummary>,
}

/// The summary of the comet: both compositions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CometSummary {
    /// The inputs.
    pub params: CometParams,
    /// Central pressure (Pa), Eq. 24.
    pub p_c_pa: f64,
    /// The diameter that would give P_c = 100 Pa (km), for comparison with the paper's value.
    pub diameter_for_p_c_100_pa_km: f64,
    /// One entry per composition.
    pub materials: Vec<CompositionSummary>,
}

fn summarise_t_agg(
    inv: &Inversion,
    t_agg_pa: f64,
    threshold_cm_s: f64,
) -> Result<TAggSummary, CometError> {
    let range = inv.phi_range();
    let at_min = inv.evaluate(t_agg_pa, range.phi_p_min)?;
    let at_cap = inv.evaluate(t_agg_pa, range.phi_p_cap)?;
    let (mut r_max, mut r_at) = (at_min.r_bounce_um, range.phi_p_min);
    for row in inv.table(t_agg_pa, R_BOUNCE_GRID_POINTS)? {
        if row.r_bounce_um > r_max {
            (r_max, r_at) = (row.r_bounce_um, row.phi_p);
        }
    }
    Ok(TAggSummary {
        t_agg_pa,
        a_over_rp_at_phi_p_cap: at_cap.a_over_rp,
        a_over_rp_at_phi_p_min: at_min.a_over_rp,
        v0_cm_s_at_phi_p_min: at_min.v0_cm_s,
        v0_cm_s_at_phi_p_cap: at_cap.v0_cm_s,
        phi_p_max_v0_below_threshold: inv.largest_phi_p_below_v0(t_agg_pa, threshold_cm_s)?,
        phi_p_p_comp_equals_p_cp: inv.p_comp_crossing_phi_p(t_agg_pa)?,
        r_bounce_max_um: r_max,
        r_bounce_max_at_phi_p: r_at,
    })
}

/// Summarises one composition over the params' T_agg range.
pub fn summarise_composition(
    params: &CometParams,
    composition: PebbleComposition,
) -> Result<CompositionSummary, CometError> {
    let inv = Inversion::new(params, composition)?;
    let range = inv.phi_range();
    let per_t_agg = params
        .t_agg_range_pa()
        .into_iter()
        .map(|t| summarise_t_agg(&inv, t, params.v0_threshold_cm_s))
        .collect::<Result<Vec<_>, _>>()?;
    let fold = |init: f64, pick: fn(f64, f64) -> f64, get: fn(&TAggSummary) -> f64| {
        per_t_agg.iter().map(get).fold(init, pick)
    };
    let a_min = fold(f64::INFINITY, f64::min, |s| s.a_over_rp_at_phi_p_cap);
    let a_max = fold(0.0, f64::max, |s| s.a_over_rp_at_phi_p_min);
    let best = per_t_agg
        .iter()
        .max_by(|a, b| a.r_bounce_max_um.total_cmp(&b.r_bounce_max_um))
        .ok_or_else(|| CometError::OutOfRange {
            name: "t_agg range",
            value: f64::NAN,
            allowed: "non-empty".into(),
        })?;
    // v0 rises with T_agg (a/r_p does), so the bound valid for the whole T_agg range is the
    // smallest of the per-T_agg bounds; `None` anywhere makes it `None`.
    let v0_bound = per_t_agg
        .iter()
        .map(|s| s.phi_p_max_v0_below_threshold)
        .try_fold(f64::INFINITY, |acc, p| p.map(|p| acc.min(p)));
    let pebble = inv.pebble();
    Ok(CompositionSummary {
        material: composition.name().into(),
        rho0_g_cm3: pebble.rho0_g_cm3,
        m0_density_g_cm3: pebble.monomer.density_g_cm3,
        r_bounce_density_g_cm3: pebble.bounce_rho0_g_cm3,
        phi_p_min: range.phi_p_min,
        phi_p_max: range.phi_p_max,
        phi_p_cap: range.phi_p_cap,
        a_over_rp_min: a_min,
        a_over_rp_max: a_max,
        p_c_pa: inv.central_pressure_pa(),
        v0_threshold_cm_s: params.v0_threshold_cm_s,
        phi_p_max_v0_below_threshold: v0_bound,
        r_bounce_max_um: best.r_bounce_max_um,
        r_bounce_max_at_phi_p: best.r_bounce_max_at_phi_p,
        r_bounce_max_at_t_agg_pa: best.t_agg_pa,
        per_t_agg,
    })
}

/// Summarises the comet for both compositions.
pub fn summarise(params: &CometParams) -> Result<CometSummary, CometError> {
    params.validate()?;
    let materials = PebbleComposition::ALL
        .into_iter()
        .map(|c| summarise_composition(params, c))
        .collect::<Result<Vec<_>, _>>()?;
    let p_c_pa = materials.first().map_or(f64::NAN, |m| m.p_c_pa);
    Ok(CometSummary {
        params: params.clone(),
        p_c_pa,
        diameter_for_p_c_100_pa_km: diameter_for_central_pressure_km(
            pa_to_dyn_cm2(100.0),
            params.bulk_density_g_cm3,
        ),
        materials,
    })
}
