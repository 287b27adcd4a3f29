//! Bootstrap confidence intervals of a fitted constant (issue 18 §1; docs/contact-model.md §7):
//! refit on B resampled data sets and take the 2.5, 50 and 97.5 % percentiles.
//!
//! Where the data name each point's pebble realization, whole pebbles are resampled within each
//! (material, phi_s, n_p) stratum: collisions on one pebble share its structure, so they are not
//! independent, and resampling single collisions would understate the scatter between pebbles.
//! Otherwise single points are resampled.

use std::collections::BTreeMap;

use rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::data::{FitPoint, PebbleKey};
use crate::error::ModelError;
use crate::fit::FitResult;

/// Most bootstrap replicates: 10^4 puts the percentiles' own sampling error far below the
/// interval's width, and bounds a request's time (each replicate is a full fit).
pub const MAX_BOOTSTRAP: usize = 10_000;

/// What one bootstrap replicate draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Resample {
    /// Whole pebbles (realizations) with replacement within each (material, phi_s, n_p) stratum.
    Pebbles,
    /// Single points with replacement (no realization column, or one pebble per stratum).
    Points,
}

/// The bootstrap distribution's summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BootstrapResult {
    /// Replicates requested (B).
    pub replicates: usize,
    /// Seed of the Pcg64 stream.
    pub seed: u64,
    /// What each replicate resamples.
    pub resample: Resample,
    /// Units resampled: pebbles or points.
    pub n_units: usize,
    /// Replicates whose fit failed (left out of the percentiles).
    pub n_failed: usize,
    /// 2.5 % percentile of the replicates' best values.
    pub ci95_low: f64,
    /// Median of the replicates' best values.
    pub median: f64,
    /// 97.5 % percentile.
    pub ci95_high: f64,
}

/// Checks B against [2, MAX_BOOTSTRAP] (one replicate has no spread).
pub fn check_replicates(b: usize) -> Result<(), ModelError> {
    if (2..=MAX_BOOTSTRAP).contains(&b) {
        Ok(())
    } else {
        Err(ModelError::OutOfRange {
            name: "bootstrap",
            value: b as f64,
            allowed: format!("an integer in [2, {MAX_BOOTSTRAP}]"),
        })
    }
}

/// Percentile q in [0, 1] of sorted `v` with linear interpolation (Hyndman-Fan type 7).
fn percentile(v: &[f64], q: f64) -> f64 {
    let h = (v.len() - 1) as f64 * q;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    v[lo] + (h - lo as f64) * (v[hi] - v[lo])
}

/// Resampling units: indices of the points of each unit, grouped by stratum.
fn units(pebbles: Option<&[PebbleKey]>, n: usize) -> (Resample, Vec<Vec<Vec<usize>>>) {
    if let Some(keys) =
        pebbles.filter(|k| k.len() == n && k.iter().all(|k| k.realization.is_some()))
    {
        let mut strata: BTreeMap<&str, BTreeMap<u64, Vec<usize>>> = BTreeMap::new();
        for (i, k) in keys.iter().enumerate() {
            let r = k.realization.unwrap_or(0);
            strata
                .entry(&k.stratum)
                .or_default()
                .entry(r)
                .or_default()
                .push(i);
        }
        if strata.values().any(|s| s.len() >= 2) {
            let groups = strata
                .into_values()
                .map(|s| s.into_values().collect())
                .collect();
            return (Resample::Pebbles, groups);
        }
    }
    (Resample::Points, vec![(0..n).map(|i| vec![i]).collect()])
}

/// Refits `points` on `replicates` resampled copies with `fit` and summarises the distribution
/// of the best values. `pebbles[i]` names the pebble of `points[i]` (see the module doc).
/// Deterministic for a seed. Errors: B out of range, or fewer than 2 replicates that fit.
pub fn bootstrap<F>(
    points: &[FitPoint],
    pebbles: Option<&[PebbleKey]>,
    replicates: usize,
    seed: u64,
    fit: F,
) -> Result<BootstrapResult, ModelError>
where
    F: Fn(&[FitPoint]) -> Result<FitResult, ModelError>,
{
    check_replicates(replicates)?;
    let (resample, strata) = units(pebbles, points.len());
    let mut rng = rand_pcg::Pcg64::new(u128::from(seed), 0xb007_57a9);
    let mut bests = Vec::with_capacity(replicates);
    let mut n_failed = 0;
    let mut sample = Vec::with_capacity(points.len());
    for _ in 0..replicates {
        sample.clear();
        for units in &strata {
            for _ in 0..units.len() {
                let u = &units[rng.random_range(0..units.len())];
                sample.extend(u.iter().map(|&i| points[i].clone()));
            }
        }
        match fit(&sample) {
            Ok(r) => bests.push(r.best),
            Err(_) => n_failed += 1,
        }
    }
    if bests.len() < 2 {
        return Err(ModelError::NoConvergence {
            what: "bootstrap",
            detail: format!("{n_failed} of {replicates} replicate fits failed"),
        });
    }
    bests.sort_by(f64::total_cmp);
    Ok(BootstrapResult {
        replicates,
        seed,
        resample,
        n_units: strata.iter().map(Vec::len).sum(),
        n_failed,
        ci95_low: percentile(&bests, 0.025),
        median: percentile(&bests, 0.5),
        ci95_high: percentile(&bests, 0.975),
    })
}

#[cfg(test)]
mod tests {
    use super::percentile;

    /// Type-7 percentiles of 0..=10: the q-quantile is 10 q exactly (linear interpolation).
    #[test]
    fn percentiles_interpolate_linearly() {
        let v: Vec<f64> = (0..=10).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), 5.0);
        assert!((percentile(&v, 0.025) - 0.25).abs() < 1e-12);
        assert!((percentile(&v, 0.975) - 9.75).abs() < 1e-12);
    }
}
