//! The fits of C, C_con and C_2 (paper Appendix C): which points enter them, running them in
//! order (the C_con fit uses the fitted C), and `results/fits.json`.

use std::collections::BTreeMap;
use std::path::Path;

use jkr_contact::Material;

use super::super::config::SweepConfig;
use super::super::grid::PebbleKind;
use super::super::progress::Progress;
use super::super::records::PointResult;
use super::super::stages::{FitDatum, FitKind, FitOutcome, Stages};
use super::super::store;

/// Each fit's result (or why it failed), in [`FitKind::ALL`] order.
pub(super) type Fits = Vec<(FitKind, Result<FitOutcome, String>)>;

/// The points the fits consider: the configured materials', fiducial ones only at v0 >= the
/// threshold.
fn fit_candidates<'a>(
    cfg: &'a SweepConfig,
    points: &'a [PointResult],
) -> impl Iterator<Item = &'a PointResult> + 'a {
    points
        .iter()
        .filter(|p| cfg.fit.materials.contains(&p.material))
        .filter(|p| {
            p.pebble_kind == PebbleKind::EightCell || p.v0_cm_s >= cfg.fit.fiducial_v0_min_cm_s
        })
}

/// Candidates left out before the fits because they have no contact surface (`no_contact`).
pub(super) fn no_contact_count(cfg: &SweepConfig, points: &[PointResult]) -> usize {
    fit_candidates(cfg, points)
        .filter(|p| !(p.measure.n_con > 0 && p.measure.a_over_rp > 0.0))
        .count()
}

/// The fit data: the configured materials' points, fiducial ones only at v0 >= the threshold.
pub fn fit_data(cfg: &SweepConfig, points: &[PointResult]) -> Vec<FitDatum> {
    fit_candidates(cfg, points)
        // A run that failed a guard (collision_sim::guards) is no measurement: left out, loudly.
        .filter(|p| {
            if !p.measure.valid {
                eprintln!(
                    "sweep: point {} left out of the fits: invalid ({})",
                    p.id,
                    p.measure
                        .invalid_reason
                        .as_deref()
                        .unwrap_or("no reason recorded")
                );
            }
            p.measure.valid
        })
        // A collision without contact points has no contact surface to fit.
        .filter(|p| p.measure.n_con > 0 && p.measure.a_over_rp > 0.0)
        .map(|p| FitDatum {
            material: p.material.clone(),
            phi_s: p.phi_s,
            n_p: (p.measure.monomers / 2) as u64,
            v0_cm_s: p.v0_cm_s,
            a_over_rp: p.measure.a_over_rp,
            n_con: p.measure.n_con as f64,
            r_p_cm: p.measure.r_p_cm,
            r0_cm: cfg
                .materials
                .iter()
                .find(|m| m.material.name == p.material)
                .map_or(0.0, |m| m.material.r0_cm),
            n_con_norm: p.measure.n_con_norm,
            pebble_kind: p.pebble_kind.tag().to_string(),
            id: p.id.clone(),
            realization: p.realization,
        })
        .collect()
}

/// Runs every fit on `data`; C first, since the C_con fit evaluates phi_e at the fitted C.
pub(super) fn run_fits(
    cfg: &SweepConfig,
    data: &[FitDatum],
    stages: &dyn Stages,
    progress: &Progress,
) -> Fits {
    let fit_materials: Vec<Material> = cfg
        .materials
        .iter()
        .filter(|m| cfg.fit.materials.contains(&m.material.name))
        .map(|m| m.material.clone())
        .collect();
    let mut fits: Fits = Vec::new();
    for kind in FitKind::ALL {
        let range = match kind {
            FitKind::C => cfg.fit.c_range,
            FitKind::CCon => cfg.fit.c_con_range,
            FitKind::C2 => cfg.fit.c2_range,
        };
        let c_now = fits
            .iter()
            .find(|(k, _)| *k == FitKind::C)
            .and_then(|(_, r)| r.as_ref().ok())
            .map_or(FitKind::C.paper().0, |f| f.best);
        let r = if data.len() < 2 {
            Err(format!(
                "{} fit needs at least two points with contact points, got {}",
                kind.symbol(),
                data.len()
            ))
        } else {
            stages
                .fit(kind, data, &fit_materials, range, c_now)
                .map_err(|e| e.to_string())
        };
        match &r {
            Ok(f) => progress.line(&format!(
                "fit {}: best {:.4}, sigma^2 = {:.4} (paper {}, {})",
                kind.symbol(),
                f.best,
                f.sigma2_min,
                kind.paper().0,
                kind.paper().1
            )),
            Err(e) => progress.line(&format!("fit {}: {e}", kind.symbol())),
        }
        fits.push((kind, r));
    }
    fits
}

/// Writes `results/fits.json`: each fit's best value, sigma^2 curve and the paper's values.
pub(super) fn write_fits_json(path: &Path, fits: &Fits) -> Result<(), String> {
    let fits_json: BTreeMap<&str, serde_json::Value> = fits
        .iter()
        .map(|(k, r)| {
            let v = match r {
                Ok(f) => {
                    let mut v = serde_json::json!({
                        "best": f.best, "sigma2_min": f.sigma2_min, "curve": f.curve,
                        "paper_best": k.paper().0, "paper_sigma2_min": k.paper().1,
                        "n_used": f.n_used, "n_skipped": f.skipped.values().sum::<usize>(),
                        "skipped": f.skipped,
                    });
                    match &f.interval {
                        Some(Ok(i)) => {
                            v["ci95_low"] = i.ci95_low.into();
                            v["ci95_high"] = i.ci95_high.into();
                            v["bootstrap_median"] = i.median.into();
                            v["bootstrap"] = serde_json::to_value(i).unwrap_or_default();
                        }
                        Some(Err(e)) => v["bootstrap_error"] = e.as_str().into(),
                        None => {}
                    }
                    v
                }
                Err(e) => serde_json::json!({ "error": e }),
            };
            (k.symbol(), v)
        })
        .collect();
    store::write_json(path, &fits_json).map_err(|e| e.to_string())
}

/// The fitted value of `k`, or the paper's where that fit failed.
pub(super) fn fitted_or_paper(fits: &Fits, k: FitKind) -> f64 {
    fits.iter()
        .find(|(kk, _)| *kk == k)
        .and_then(|(_, r)| r.as_ref().ok())
        .map(|f| f.best)
        .unwrap_or(k.paper().0)
}
