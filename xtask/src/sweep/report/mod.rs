//! The report: results as CSV and JSON, the fits, the figures (paper Figs. 4, 5, 6, 8) and
//! `report/index.md`, rebuilt from whatever the results folder holds (so `--merge` and a plain
//! run produce the same report from the same points).
//!
//! One job per module: `fits` (the fit data and the fits), `figures` (the paper's figures),
//! `budget` (the energy-budget figure and table), `tables` (CSV files and the Markdown of
//! `index.md`), `strip` (the collision previews); this one reads the records and publishes
//! the results in order.

mod budget;
mod figures;
mod fits;
mod intervals;
mod strip;
mod tables;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::config::SweepConfig;
use super::grid::Grid;
use super::integrity;
use super::progress::Progress;
use super::records;
use super::stages::{FitKind, FitOutcome, Stages};
use super::store::{self, Store};

pub use fits::fit_data;

/// What a report build produced.
#[derive(Debug, Clone)]
pub struct ReportSummary {
    /// Points in the report.
    pub points: usize,
    /// Each fit's result (or why it failed).
    pub fits: Vec<(FitKind, Result<FitOutcome, String>)>,
    /// `report/index.md`.
    pub index: PathBuf,
    /// Summed wall time of every recorded invocation (s).
    pub wall_s: f64,
    /// Monomer-steps recorded by every unit of work.
    pub monomer_steps: f64,
}

impl ReportSummary {
    /// The fitted C and its sigma^2, if the fit succeeded.
    pub fn c_fit(&self) -> Option<&FitOutcome> {
        self.fits
            .iter()
            .find(|(k, _)| *k == FitKind::C)
            .and_then(|(_, r)| r.as_ref().ok())
    }
}

/// Marks the report as built from `points` points.
#[derive(Debug, Serialize, Deserialize)]
struct Stamp {
    points: usize,
}

/// Whether the report is current: built from all `points` grid points, and `results/` and
/// `report/` verify against their checksums (`Err` says what does not).
pub fn is_current(store: &Store, points: usize) -> Result<(), String> {
    let (results, report) = (store.results_dir(), store.report_dir());
    if !report.join("index.md").is_file() {
        return Err("report/index.md is missing".into());
    }
    integrity::verify(
        &results,
        &["points.csv", "points.json", "fit-data.csv", "fits.json"],
    )
    .map_err(|e| format!("results/{e}"))?;
    integrity::verify(&report, &["index.md", "complete.json"])
        .map_err(|e| format!("report/{e}"))?;
    match store::read_json::<Stamp>(&report.join("complete.json")) {
        Ok(s) if s.points == points => Ok(()),
        Ok(s) => Err(format!("built from {} of {points} points", s.points)),
        Err(e) => Err(e.to_string()),
    }
}

/// Builds the report from every point result in the folder.
pub fn build(
    store: &Store,
    cfg: &SweepConfig,
    grid: &Grid,
    stages: &dyn Stages,
    progress: &Progress,
) -> Result<ReportSummary, String> {
    let mut points = records::load_points(store, grid).map_err(|e| e.to_string())?;
    // Tables read best in grid order (material as configured, then phi_s, pebble, v0), not in
    // the id order the folder uses.
    let mat_index = |name: &str| cfg.materials.iter().position(|m| m.material.name == name);
    points.sort_by(|a, b| {
        mat_index(&a.material)
            .cmp(&mat_index(&b.material))
            .then(a.phi_s.total_cmp(&b.phi_s))
            .then(a.pebble_kind.cmp(&b.pebble_kind))
            .then(a.v0_cm_s.total_cmp(&b.v0_cm_s))
            .then(a.realization.cmp(&b.realization))
            .then(a.orientation.cmp(&b.orientation))
    });
    let pebbles = records::load_pebbles(store).map_err(|e| e.to_string())?;
    let runs = records::load_runs(store);
    let results = store.results_dir();
    let report = store.report_dir();
    for d in [&results, &report] {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    progress.line(&format!(
        "report: {} points -> {}",
        points.len(),
        report.display()
    ));

    tables::write_points_csv(&results.join("points.csv"), &points)?;
    intervals::write_point_stats_csv(
        &results.join("point-stats.csv"),
        &intervals::point_stats(&points),
    )?;
    store::write_json(&results.join("points.json"), &points).map_err(|e| e.to_string())?;
    store::write_json(&results.join("pebbles.json"), &pebbles).map_err(|e| e.to_string())?;
    let data = fits::fit_data(cfg, &points);
    tables::write_fit_csv(&results.join("fit-data.csv"), &data)?;
    store::write_json(&results.join("fit-data.json"), &data).map_err(|e| e.to_string())?;

    let fits = fits::run_fits(cfg, &data, stages, progress);
    fits::write_fits_json(&results.join("fits.json"), &fits)?;
    let c = fits::fitted_or_paper(&fits, FitKind::C);
    let c_con = fits::fitted_or_paper(&fits, FitKind::CCon);

    let mut notes = Vec::new();
    let mut figs = figures::draw_figures(
        store, cfg, &points, &fits, c, c_con, stages, &report, &mut notes,
    );
    budget::draw(
        store, cfg, &points, &report, &results, &mut figs, &mut notes,
    );
    for n in &notes {
        progress.line(&format!("report: {n}"));
    }

    let comet = stages.comet_summary(&report.join("fig7_comet67p.svg"));
    match &comet {
        Ok(v) => {
            store::write_json(&results.join("comet67p.json"), v).map_err(|e| e.to_string())?;
            figs.push((
                "fig7_comet67p.svg".into(),
                "Fig. 7 (from comet67p): a/r_p, v0, P_c,p against P_comp, and r_bounce against \
                 phi_p for 67P, both materials and both ends of the T_agg range."
                    .into(),
            ));
        }
        Err(e) => notes.push(format!("comet 67P: {e}")),
    }
    figures::png_copies(&report, &mut figs, &mut notes);
    let names: Vec<String> = cfg
        .materials
        .iter()
        .map(|m| m.material.name.clone())
        .collect();
    strip::copy_previews(store, &names, &points, &report, &mut figs, &mut notes);

    let model_at = tables::model_at(cfg, &points, stages, c, c_con);
    let wall_s: f64 = runs.iter().map(|r| r.wall_s).sum();
    let monomer_steps = points.iter().map(|p| p.monomer_steps).sum::<f64>()
        + pebbles.iter().map(|p| p.info.monomer_steps).sum::<f64>();
    let md = tables::index_md(tables::IndexInputs {
        cfg,
        points: &points,
        model_at: &model_at,
        pebbles: &pebbles,
        runs: &runs,
        fits: &fits,
        data_len: data.len(),
        no_contact: fits::no_contact_count(cfg, &points),
        figs: &figs,
        notes: &notes,
        comet: &comet.map_err(|e| e.to_string()),
        c,
        c_con,
        wall_s,
        monomer_steps,
    });
    let index = report.join("index.md");
    store::write_atomic(&index, md.as_bytes()).map_err(|e| e.to_string())?;
    store::write_json(
        &report.join("complete.json"),
        &Stamp {
            points: points.len(),
        },
    )
    .map_err(|e| e.to_string())?;
    integrity::seal(&results).map_err(|e| e.to_string())?;
    integrity::seal(&report).map_err(|e| e.to_string())?;
    progress.line(&format!("report written: {}", index.display()));
    Ok(ReportSummary {
        points: points.len(),
        fits,
        index,
        wall_s,
        monomer_steps,
    })
}
