//! The report's bootstrap intervals of the fitted constants (issue 18 §1): contact-model's
//! bootstrap over the sweep's pebbles, each (material, phi_s, pebble kind, realization) one unit.

use super::types::{FitDatum, FitInterval};

/// Bootstrap replicates per fit in the report: a percentile's sampling error is then a few
/// percent of the interval's width, at a cost of 200 fits (well under a second on the paper's grid).
pub(crate) const REPORT_BOOTSTRAP: usize = 200;

/// Seed of the report's bootstrap (fixed, so a report rebuilt from the same points is identical).
pub(crate) const REPORT_BOOTSTRAP_SEED: u64 = 1;

/// The 95 % interval of the fit `run` over `points` (`points[i]` made from `data[i]`), whole
/// pebbles resampled within each (material, phi_s, kind) stratum where there are several
/// realizations, single points otherwise.
pub(crate) fn bootstrap_interval<F>(
    data: &[FitDatum],
    points: &[contact_model::FitPoint],
    run: F,
) -> Result<FitInterval, String>
where
    F: Fn(
        &[contact_model::FitPoint],
    ) -> Result<contact_model::FitResult, contact_model::ModelError>,
{
    let pebbles: Vec<contact_model::data::PebbleKey> = data
        .iter()
        .map(|d| contact_model::data::PebbleKey {
            stratum: format!("{} phi_s={} {}", d.material, d.phi_s, d.pebble_kind),
            realization: Some(u64::from(d.realization)),
        })
        .collect();
    let b = contact_model::bootstrap(
        points,
        Some(&pebbles),
        REPORT_BOOTSTRAP,
        REPORT_BOOTSTRAP_SEED,
        run,
    )
    .map_err(|e| e.to_string())?;
    Ok(FitInterval {
        ci95_low: b.ci95_low,
        median: b.median,
        ci95_high: b.ci95_high,
        replicates: b.replicates,
        resample: match b.resample {
            contact_model::Resample::Pebbles => "pebbles".into(),
            contact_model::Resample::Points => "points".into(),
        },
        n_units: b.n_units,
        n_failed: b.n_failed,
    })
}
