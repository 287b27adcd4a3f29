//! How sure the report's numbers are (issue 18 §1-2): the fitted constants as value [low, high]
//! with the points used and skipped, and per grid point the mean over runs (realizations x
//! orientations), the scatter between runs and the Monte Carlo error side by side
//! (`results/point-stats.csv`, docs/sweep.md).

use std::fmt::Write as _;
use std::path::Path;

use super::super::grid::PebbleKind;
use super::super::records::PointResult;
use super::super::store;
use super::fits::Fits;

/// The "Fitted constants" table: value [ci95_low, ci95_high], sigma^2, points used and skipped.
pub(super) fn fits_table(fits: &Fits, no_contact: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| constant | this sweep [95% interval] | sigma^2 | points used | skipped | paper | paper sigma^2 |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    let mut resample = None;
    for (k, r) in fits {
        let (pb, ps) = k.paper();
        match r {
            Ok(f) => {
                let interval = match &f.interval {
                    Some(Ok(i)) => {
                        resample = Some((i.replicates, i.resample.clone(), i.n_units, i.n_failed));
                        format!(" [{:.3}, {:.3}]", i.ci95_low, i.ci95_high)
                    }
                    Some(Err(e)) => format!(" (no interval: {e})"),
                    None => String::new(),
                };
                let skipped = if f.skipped.is_empty() {
                    "0".to_string()
                } else {
                    f.skipped
                        .iter()
                        .map(|(k, n)| format!("{n} {k}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                let _ = writeln!(
                    s,
                    "| {} | {:.3}{interval} | {:.3} | {} | {skipped} | {pb} | {ps} |",
                    k.symbol(),
                    f.best,
                    f.sigma2_min,
                    f.n_used
                );
            }
            Err(e) => {
                let _ = writeln!(
                    s,
                    "| {} | not fitted: {e} | | | | {pb} | {ps} |",
                    k.symbol()
                );
            }
        }
    }
    if let Some((b, what, n, failed)) = resample {
        let _ = writeln!(
            s,
            "\nIntervals: 2.5-97.5 % percentiles of {b} bootstrap refits resampling {n} {what} \
             ({failed} replicate fits failed in the last fit){}.",
            if what == "points" {
                "; with one realization per (material, phi_s) single collisions are resampled, \
                 which ignores the scatter between pebbles (set `pebbles.realizations` >= 2)"
            } else {
                "; whole pebbles are drawn within each (material, phi_s, pebble kind), since \
                 collisions on one pebble are correlated"
            }
        );
    }
    if no_contact > 0 {
        let _ = writeln!(
            s,
            "\n{no_contact} point(s) without a contact surface (N_con = 0 or a/r_p = 0) were \
             left out before the fits (no_contact)."
        );
    }
    s
}

/// One grid point (material, phi_s, pebble kind, v0) over its runs.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct PointStats {
    pub(super) material: String,
    pub(super) phi_s: f64,
    pub(super) kind: PebbleKind,
    pub(super) v0_cm_s: f64,
    /// Runs (realizations x orientations).
    pub(super) runs: usize,
    pub(super) a_over_rp_mean: f64,
    /// Sample standard deviation between runs (NaN for one run).
    pub(super) a_over_rp_std: f64,
    /// Root mean square of the runs' Monte Carlo errors (paper Eq. B1).
    pub(super) a_over_rp_mc_err: f64,
    pub(super) n_con_norm_mean: f64,
    pub(super) n_con_norm_std: f64,
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let std = if v.len() < 2 {
        f64::NAN
    } else {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    };
    (mean, std)
}

/// Groups `points` (sorted by grid point, as the report sorts them) per grid point.
pub(super) fn point_stats(points: &[PointResult]) -> Vec<PointStats> {
    let same = |a: &PointResult, b: &PointResult| {
        a.material == b.material
            && a.phi_s == b.phi_s
            && a.pebble_kind == b.pebble_kind
            && a.v0_cm_s == b.v0_cm_s
    };
    let mut out = Vec::new();
    let mut i = 0;
    while i < points.len() {
        let mut j = i + 1;
        while j < points.len() && same(&points[i], &points[j]) {
            j += 1;
        }
        let run = &points[i..j];
        let a: Vec<f64> = run.iter().map(|p| p.measure.a_over_rp).collect();
        let n: Vec<f64> = run.iter().map(|p| p.measure.n_con_norm).collect();
        let (a_mean, a_std) = mean_std(&a);
        let (n_mean, n_std) = mean_std(&n);
        let mc = (run
            .iter()
            .map(|p| p.measure.a_over_rp_err.powi(2))
            .sum::<f64>()
            / run.len() as f64)
            .sqrt();
        out.push(PointStats {
            material: points[i].material.clone(),
            phi_s: points[i].phi_s,
            kind: points[i].pebble_kind,
            v0_cm_s: points[i].v0_cm_s,
            runs: run.len(),
            a_over_rp_mean: a_mean,
            a_over_rp_std: a_std,
            a_over_rp_mc_err: mc,
            n_con_norm_mean: n_mean,
            n_con_norm_std: n_std,
        });
        i = j;
    }
    out
}

/// Writes `results/point-stats.csv` (one row per grid point; an empty std is a single run).
pub(super) fn write_point_stats_csv(path: &Path, stats: &[PointStats]) -> Result<(), String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let f = |x: f64| {
        if x.is_finite() {
            x.to_string()
        } else {
            String::new()
        }
    };
    w.write_record([
        "material",
        "phi_s",
        "pebble_kind",
        "v0_cm_s",
        "runs",
        "a_over_rp_mean",
        "a_over_rp_std_between_runs",
        "a_over_rp_mc_err",
        "n_con_norm_mean",
        "n_con_norm_std_between_runs",
    ])
    .map_err(|e| e.to_string())?;
    for s in stats {
        w.write_record([
            s.material.clone(),
            s.phi_s.to_string(),
            s.kind.tag().to_string(),
            s.v0_cm_s.to_string(),
            s.runs.to_string(),
            f(s.a_over_rp_mean),
            f(s.a_over_rp_std),
            f(s.a_over_rp_mc_err),
            f(s.n_con_norm_mean),
            f(s.n_con_norm_std),
        ])
        .map_err(|e| e.to_string())?;
    }
    let bytes = w.into_inner().map_err(|e| e.to_string())?;
    store::write_atomic(path, &bytes).map_err(|e| e.to_string())
}

/// The "Scatter between runs" section of `index.md`.
pub(super) fn scatter_md(points: &[PointResult]) -> String {
    let stats = point_stats(points);
    let mut s = String::new();
    let _ = writeln!(s, "\n## Scatter between runs\n");
    let _ = writeln!(
        s,
        "Per grid point: the mean over its runs (realizations x orientations), the sample \
         standard deviation between runs and the Monte Carlo error of a/r_p (paper Eq. B1, \
         rms over the runs) side by side; '-' where there is one run. Also in \
         `../results/point-stats.csv`.\n"
    );
    let _ = writeln!(
        s,
        "| material | phi_s | pebble | v0 (cm/s) | runs | a/r_p mean | std between runs | MC error | N_con (r_p/r0)^-2 mean | std between runs |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    let f = |x: f64| {
        if x.is_finite() {
            format!("{x:.4}")
        } else {
            "-".into()
        }
    };
    for p in &stats {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            p.material,
            p.phi_s,
            p.kind.tag(),
            p.v0_cm_s,
            p.runs,
            f(p.a_over_rp_mean),
            f(p.a_over_rp_std),
            f(p.a_over_rp_mc_err),
            f(p.n_con_norm_mean),
            f(p.n_con_norm_std)
        );
    }
    s
}
