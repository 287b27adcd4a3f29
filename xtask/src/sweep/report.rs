//! The report: results as CSV and JSON, the fits, the figures (paper Figs. 4, 5, 6, 8) and
//! `report/index.md`, rebuilt from whatever the results folder holds (so `--merge` and a plain
//! run produce the same report from the same points).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use jkr_contact::Material;
use serde::{Deserialize, Serialize};

use super::config::SweepConfig;
use super::figures::{self, Axes, Line, Markers, Panel};
use super::grid::{Grid, PebbleKind};
use super::progress::Progress;
use super::records::{self, PebbleRecord, PointResult, RunRecord};
use super::stages::{FitDatum, FitKind, FitOutcome, Stages};
use super::store::{self, Store};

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

/// Whether `report/index.md` exists and was built from all `points` grid points.
pub fn is_current(store: &Store, points: usize) -> bool {
    let stamp = store.report_dir().join("complete.json");
    store.report_dir().join("index.md").is_file()
        && store::read_json::<Stamp>(&stamp).is_ok_and(|s| s.points == points)
}

/// The fit data: the configured materials' points, fiducial ones only at v0 >= the threshold.
pub fn fit_data(cfg: &SweepConfig, points: &[PointResult]) -> Vec<FitDatum> {
    points
        .iter()
        .filter(|p| cfg.fit.materials.contains(&p.material))
        .filter(|p| {
            p.pebble_kind == PebbleKind::EightCell || p.v0_cm_s >= cfg.fit.fiducial_v0_min_cm_s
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
        })
        .collect()
}

fn write_points_csv(path: &Path, points: &[PointResult]) -> Result<(), String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "id",
        "material",
        "phi_s",
        "pebble_kind",
        "v0_cm_s",
        "orientation",
        "seed",
        "outcome",
        "a_cm",
        "r_p_cm",
        "a_over_rp",
        "a_over_rp_err",
        "n_con",
        "n_con_norm",
        "monomers",
        "steps",
        "momentum_error",
        "energy_error",
        "wall_s",
    ])
    .map_err(|e| e.to_string())?;
    for p in points {
        let m = &p.measure;
        w.write_record([
            p.id.clone(),
            p.material.clone(),
            p.phi_s.to_string(),
            p.pebble_kind.tag().to_string(),
            p.v0_cm_s.to_string(),
            p.orientation.to_string(),
            p.seed.to_string(),
            m.outcome.clone(),
            m.a_cm.to_string(),
            m.r_p_cm.to_string(),
            m.a_over_rp.to_string(),
            m.a_over_rp_err.to_string(),
            m.n_con.to_string(),
            m.n_con_norm.to_string(),
            m.monomers.to_string(),
            m.steps.to_string(),
            m.momentum_error.to_string(),
            m.energy_error.to_string(),
            format!("{:.3}", p.wall_s),
        ])
        .map_err(|e| e.to_string())?;
    }
    let bytes = w.into_inner().map_err(|e| e.to_string())?;
    store::write_atomic(path, &bytes).map_err(|e| e.to_string())
}

fn write_fit_csv(path: &Path, data: &[FitDatum]) -> Result<(), String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for d in data {
        w.serialize(d).map_err(|e| e.to_string())?;
    }
    let bytes = w.into_inner().map_err(|e| e.to_string())?;
    store::write_atomic(path, &bytes).map_err(|e| e.to_string())
}

fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let (a, b) = (lo.log10(), hi.log10());
    (0..n)
        .map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1).max(1) as f64))
        .collect()
}

const ICE_BLUE: (u8, u8, u8) = (0, 60, 190);
const SIL_RED: (u8, u8, u8) = (190, 40, 0);

fn base_color(material_index: usize) -> (u8, u8, u8) {
    [ICE_BLUE, SIL_RED, (0, 130, 60), (120, 0, 150)][material_index % 4]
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

    write_points_csv(&results.join("points.csv"), &points)?;
    store::write_json(&results.join("points.json"), &points).map_err(|e| e.to_string())?;
    store::write_json(&results.join("pebbles.json"), &pebbles).map_err(|e| e.to_string())?;
    let data = fit_data(cfg, &points);
    write_fit_csv(&results.join("fit-data.csv"), &data)?;
    store::write_json(&results.join("fit-data.json"), &data).map_err(|e| e.to_string())?;

    let fit_materials: Vec<Material> = cfg
        .materials
        .iter()
        .filter(|m| cfg.fit.materials.contains(&m.material.name))
        .map(|m| m.material.clone())
        .collect();
    let mut fits: Vec<(FitKind, Result<FitOutcome, String>)> = Vec::new();
    // C first: the C_con fit evaluates phi_e at the fitted C.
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
                .fit(kind, &data, &fit_materials, range, c_now)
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
    let fits_json: BTreeMap<&str, serde_json::Value> = fits
        .iter()
        .map(|(k, r)| {
            let v = match r {
                Ok(f) => serde_json::json!({
                    "best": f.best, "sigma2_min": f.sigma2_min, "curve": f.curve,
                    "paper_best": k.paper().0, "paper_sigma2_min": k.paper().1,
                }),
                Err(e) => serde_json::json!({ "error": e }),
            };
            (k.symbol(), v)
        })
        .collect();
    store::write_json(&results.join("fits.json"), &fits_json).map_err(|e| e.to_string())?;

    let fitted = |k: FitKind| {
        fits.iter()
            .find(|(kk, _)| *kk == k)
            .and_then(|(_, r)| r.as_ref().ok())
            .map(|f| f.best)
    };
    let c = fitted(FitKind::C).unwrap_or(FitKind::C.paper().0);
    let c_con = fitted(FitKind::CCon).unwrap_or(FitKind::CCon.paper().0);

    let mut notes = Vec::new();
    let mut figs = draw_figures(
        store, cfg, &points, &fits, c, c_con, stages, &report, &mut notes,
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
    // PNG copies beside the SVGs, for documents and viewers without SVG support.
    for (name, caption) in figs.iter_mut() {
        let svg = report.join(&*name);
        match super::png::svg_to_png(&svg, &svg.with_extension("png")) {
            Ok(()) => caption.push_str(&format!(
                " (PNG: `{}`)",
                Path::new(&*name).with_extension("png").display()
            )),
            Err(e) => notes.push(format!("PNG of {name}: {e}")),
        }
    }

    // The model's a/r_p at each point's v0 (fitted C), for the table.
    let model_at: Vec<Option<f64>> = points
        .iter()
        .map(|p| {
            let m = cfg
                .materials
                .iter()
                .find(|m| m.material.name == p.material)?;
            let curve = stages
                .model_curve(&m.material, p.phi_s, c, c_con, &[p.v0_cm_s])
                .ok()?;
            curve.first().map(|m| m.a_over_rp)
        })
        .collect();
    let wall_s: f64 = runs.iter().map(|r| r.wall_s).sum();
    let monomer_steps = points.iter().map(|p| p.monomer_steps).sum::<f64>()
        + pebbles.iter().map(|p| p.info.monomer_steps).sum::<f64>();
    let md = index_md(IndexInputs {
        cfg,
        points: &points,
        model_at: &model_at,
        pebbles: &pebbles,
        runs: &runs,
        fits: &fits,
        data_len: data.len(),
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
    progress.line(&format!("report written: {}", index.display()));
    Ok(ReportSummary {
        points: points.len(),
        fits,
        index,
        wall_s,
        monomer_steps,
    })
}

/// (file name, caption) of each figure drawn.
type Figs = Vec<(String, String)>;

#[allow(clippy::too_many_arguments)]
fn draw_figures(
    store: &Store,
    cfg: &SweepConfig,
    points: &[PointResult],
    fits: &[(FitKind, Result<FitOutcome, String>)],
    c: f64,
    c_con: f64,
    stages: &dyn Stages,
    report: &Path,
    notes: &mut Vec<String>,
) -> Figs {
    let mut figs = Vec::new();
    let mut fig4 = Vec::new();
    let mut fig6 = Vec::new();
    let mut fig5 = Vec::new();
    for (mi, mg) in cfg.materials.iter().enumerate() {
        let name = &mg.material.name;
        let mine: Vec<&PointResult> = points.iter().filter(|p| &p.material == name).collect();
        let (v_lo, v_hi) = (
            mg.v0_cm_s.first().copied().unwrap_or(1.0) / 2.0,
            mg.v0_cm_s.last().copied().unwrap_or(1e3) * 2.0,
        );
        let v0s = logspace(v_lo, v_hi, 80);
        let mut p4 = Panel {
            title: format!("{name}: v0 vs a/r_p (lines: model, C = {c:.3})"),
            ..Panel::default()
        };
        let mut p6 = Panel {
            title: format!("{name}: N_con (lines: model, C_con = {c_con:.3})"),
            ..Panel::default()
        };
        let mut p5 = Panel {
            title: format!("{name}: connections / initial"),
            ..Panel::default()
        };
        let n_phi = mg.phi_s.len();
        for (pi, &phi) in mg.phi_s.iter().enumerate() {
            let color = figures::shade(base_color(mi), pi, n_phi);
            for kind in [PebbleKind::Fiducial, PebbleKind::EightCell] {
                let sel: Vec<&&PointResult> = mine
                    .iter()
                    .filter(|p| p.phi_s == phi && p.pebble_kind == kind)
                    .collect();
                if sel.is_empty() {
                    continue;
                }
                let label = format!("phi_s = {phi} ({})", kind.tag());
                p4.markers.push(Markers {
                    label: label.clone(),
                    color,
                    cross: kind == PebbleKind::EightCell,
                    points: sel
                        .iter()
                        .map(|p| {
                            let (y, e) = (p.measure.a_over_rp, p.measure.a_over_rp_err);
                            (p.v0_cm_s, y, y - e, y + e)
                        })
                        .collect(),
                });
                p6.markers.push(Markers {
                    label,
                    color,
                    cross: kind == PebbleKind::EightCell,
                    points: sel
                        .iter()
                        .map(|p| {
                            let y = p.measure.n_con_norm;
                            (p.measure.a_over_rp, y, y, y)
                        })
                        .collect(),
                });
                for p in &sel {
                    let path = store.point_dir(&p.id).join(records::SERIES_FILE);
                    match records::read_connections(&path) {
                        Ok(series) if !series.is_empty() => {
                            let first = series[0].connections.max(1) as f64;
                            p5.lines.push(Line {
                                label: format!(
                                    "phi_s = {phi}, v0 = {} ({})",
                                    p.v0_cm_s,
                                    kind.tag()
                                ),
                                color,
                                // Thicker for faster collisions (the paper uses line styles).
                                width: 1 + mg
                                    .v0_cm_s
                                    .iter()
                                    .position(|v| *v == p.v0_cm_s)
                                    .unwrap_or(0)
                                    .min(3) as u32,
                                points: series
                                    .iter()
                                    .map(|s| (s.step as f64, s.connections as f64 / first))
                                    .collect(),
                            });
                        }
                        Ok(_) => notes.push(format!("{}: empty connection series", p.id)),
                        Err(e) => notes.push(e),
                    }
                }
            }
            match stages.model_curve(&mg.material, phi, c, c_con, &v0s) {
                Ok(curve) => {
                    p4.lines.push(Line {
                        label: String::new(),
                        color,
                        width: 2,
                        points: curve.iter().map(|m| (m.v0_cm_s, m.a_over_rp)).collect(),
                    });
                    p6.lines.push(Line {
                        label: String::new(),
                        color,
                        width: 2,
                        points: curve.iter().map(|m| (m.a_over_rp, m.n_con_norm)).collect(),
                    });
                }
                Err(e) => notes.push(format!("model curve {name} phi_s = {phi}: {e}")),
            }
        }
        // a = r_p, the dashed line of the paper's Fig. 4.
        p4.lines.push(Line {
            label: "a = r_p".into(),
            color: plotters::style::RGBColor(120, 120, 120),
            width: 1,
            points: vec![(v_lo, 1.0), (v_hi, 1.0)],
        });
        fig4.push(p4);
        fig6.push(p6);
        fig5.push(p5);
    }
    let mut draw =
        |file: &str, caption: &str, title: &str, axes: Axes, panels: &[Panel]| match figures::draw(
            &report.join(file),
            title,
            &axes,
            panels,
        ) {
            Ok(()) => figs.push((file.to_string(), caption.to_string())),
            Err(e) => notes.push(e.to_string()),
        };
    draw(
        "fig4_v0_a_over_rp.svg",
        "Fig. 4: collision velocity v0 against a/r_p; markers: simulations (circles fiducial, \
         crosses eight-cell) with Monte Carlo errors 0.29/sqrt(N_con); lines: the model at the \
         fitted C; grey: a = r_p.",
        "Fig. 4: v0 vs a/r_p",
        Axes {
            x_label: "v0 (cm/s)".into(),
            y_label: "a / r_p".into(),
            x_log: true,
            y_log: true,
            legend_lower_right: false,
        },
        &fig4,
    );
    draw(
        "fig5_connections.svg",
        "Fig. 5: monomer-monomer connections relative to the first sample, against time step.",
        "Fig. 5: connections over time",
        Axes {
            x_label: "step".into(),
            y_label: "connections / initial".into(),
            x_log: false,
            y_log: false,
            legend_lower_right: true,
        },
        &fig5,
    );
    draw(
        "fig6_n_con.svg",
        "Fig. 6: a/r_p against N_con (r_p/r0)^-2; lines: the model (Eqs. 6, 15) at the fitted C \
         and C_con.",
        "Fig. 6: N_con",
        Axes {
            x_label: "a / r_p".into(),
            y_label: "N_con (r_p/r0)^-2".into(),
            x_log: true,
            y_log: true,
            legend_lower_right: false,
        },
        &fig6,
    );
    // Fig. 8 (and the C_con and C_2 curves of Appendices A and C): contact-model's own plot.
    let mut any = false;
    for (k, r) in fits {
        let Ok(f) = r else { continue };
        let file = format!(
            "fig8_sigma2_{}.svg",
            k.symbol().to_lowercase().replace('_', "")
        );
        match stages.plot_sigma2(*k, f, &report.join(&file)) {
            Ok(()) => {
                any = true;
                figs.push((
                    file,
                    format!(
                        "Fig. 8 / Appendix C: sigma^2 against {}; minimum {:.3} at {:.3} (paper: {} at {}).",
                        k.symbol(),
                        f.sigma2_min,
                        f.best,
                        k.paper().1,
                        k.paper().0
                    ),
                ))
            }
            Err(e) => notes.push(e.to_string()),
        }
    }
    if !any {
        notes.push("Fig. 8 not drawn: no fit succeeded".into());
    }
    figs
}

struct IndexInputs<'a> {
    cfg: &'a SweepConfig,
    points: &'a [PointResult],
    model_at: &'a [Option<f64>],
    pebbles: &'a [PebbleRecord],
    runs: &'a [RunRecord],
    fits: &'a [(FitKind, Result<FitOutcome, String>)],
    data_len: usize,
    figs: &'a Figs,
    notes: &'a [String],
    comet: &'a Result<serde_json::Value, String>,
    c: f64,
    c_con: f64,
    wall_s: f64,
    monomer_steps: f64,
}

fn index_md(x: IndexInputs<'_>) -> String {
    let mut s = String::new();
    let cfg = x.cfg;
    let _ = writeln!(s, "# Sweep report: {}\n", cfg.name);
    if !cfg.description.is_empty() {
        let _ = writeln!(s, "{}\n", cfg.description);
    }
    let _ = writeln!(
        s,
        "Config hash `{}`, master seed {}, {}-monomer cells{}, compression rate C_v = {} \
         ({:?} box), dt = {} t_c, k_n = {} in collisions, at most {} steps per collision. \
         The config is `../sweep.toml`; every point's files are under `../points/`.\n",
        cfg.numbers_hash(),
        cfg.master_seed,
        cfg.pebbles.cell_monomers,
        if cfg.pebbles.eight_cell {
            " and eight-cell pebbles"
        } else {
            ""
        },
        cfg.pebbles.compression_strain_rate,
        cfg.pebbles.compression_box_motion,
        cfg.collision.dt_over_tc,
        cfg.collision.k_n,
        cfg.collision.max_steps
    );

    let _ = writeln!(s, "## Fitted constants\n");
    let _ = writeln!(
        s,
        "Fitted over {} points ({} pebbles; fiducial pebbles at v0 >= {} cm/s, eight-cell \
         pebbles at every v0), as in the paper's Appendix C.\n",
        x.data_len,
        cfg.fit.materials.join(", "),
        cfg.fit.fiducial_v0_min_cm_s
    );
    let _ = writeln!(
        s,
        "| constant | this sweep | sigma^2 | paper | paper sigma^2 |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for (k, r) in x.fits {
        let (pb, ps) = k.paper();
        match r {
            Ok(f) => {
                let _ = writeln!(
                    s,
                    "| {} | {:.3} | {:.3} | {pb} | {ps} |",
                    k.symbol(),
                    f.best,
                    f.sigma2_min
                );
            }
            Err(e) => {
                let _ = writeln!(s, "| {} | not fitted: {e} | | {pb} | {ps} |", k.symbol());
            }
        }
    }
    let _ = writeln!(
        s,
        "\nsigma^2 is a sum over points (Eq. C1), so it grows with the number of points; compare \
         it with the paper's only for a grid of the paper's size.\n"
    );

    let _ = writeln!(s, "## Figures\n");
    for (file, caption) in x.figs {
        let _ = writeln!(s, "![{file}]({file})\n\n{caption}\n");
    }
    if !x.notes.is_empty() {
        let _ = writeln!(s, "Notes:\n");
        for n in x.notes {
            let _ = writeln!(s, "- {n}");
        }
        let _ = writeln!(s);
    }

    let _ = writeln!(s, "## Every point\n");
    let _ = writeln!(
        s,
        "The model column is a/r_p from Eqs. 6 and 14 at the fitted C = {:.3} (C_con = {:.3}; \
         '-' where the model saturates). Also in `../results/points.csv` and \
         `../results/points.json`.\n",
        x.c, x.c_con
    );
    let _ = writeln!(
        s,
        "| material | phi_s | pebble | v0 (cm/s) | outcome | a/r_p | err | model | N_con | N_con (r_p/r0)^-2 | r_p (um) | monomers | steps | wall (s) |"
    );
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for (p, model) in x.points.iter().zip(x.model_at) {
        let m = &p.measure;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.4} | {:.4} | {} | {} | {:.4} | {:.3} | {} | {} | {:.1} |",
            p.material,
            p.phi_s,
            p.pebble_kind.tag(),
            p.v0_cm_s,
            m.outcome,
            m.a_over_rp,
            m.a_over_rp_err,
            model.map_or("-".to_string(), |x| format!("{x:.4}")),
            m.n_con,
            m.n_con_norm,
            m.r_p_cm * 1e4,
            m.monomers,
            m.steps,
            p.wall_s
        );
    }

    let _ = writeln!(s, "\n## Prepared pebbles\n");
    let _ = writeln!(
        s,
        "| unit | stage | monomers | contacts | phi | r_c (um) | wall (s) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for p in x.pebbles {
        let i = &p.info;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {:.1} |",
            p.id,
            p.stage,
            i.monomers,
            i.contacts,
            i.filling_factor
                .map(|f| format!("{f:.4}"))
                .unwrap_or_default(),
            i.characteristic_radius_cm
                .map(|r| format!("{:.3}", r * 1e4))
                .unwrap_or_default(),
            i.wall_s
        );
    }

    let _ = writeln!(s, "\n## Comet 67P summary\n");
    match x.comet {
        Ok(v) => {
            let _ = writeln!(
                s,
                "From comet67p with the paper's 67P parameters (Sect. 5; the full summary is \
                 `../results/comet67p.json`).\n"
            );
            let _ = writeln!(
                s,
                "| pebbles | phi_p min | a/r_p range | largest phi_p with v0 below {} cm/s | \
                 largest r_bounce (um) | P_c (Pa) |",
                v.pointer("/materials/0/v0_threshold_cm_s")
                    .and_then(|x| x.as_f64())
                    .map_or("the threshold".to_string(), |x| x.to_string())
            );
            let _ = writeln!(s, "|---|---|---|---|---|---|");
            let num = |m: &serde_json::Value, k: &str, prec: usize| {
                m.get(k)
                    .and_then(|x| x.as_f64())
                    .map_or("-".to_string(), |x| format!("{x:.prec$}"))
            };
            for m in v
                .get("materials")
                .and_then(|x| x.as_array())
                .into_iter()
                .flatten()
            {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} - {} | {} | {} | {} |",
                    m.get("material").and_then(|x| x.as_str()).unwrap_or("?"),
                    num(m, "phi_p_min", 3),
                    num(m, "a_over_rp_min", 4),
                    num(m, "a_over_rp_max", 4),
                    num(m, "phi_p_max_v0_below_threshold", 3),
                    num(m, "r_bounce_max_um", 0),
                    num(m, "p_c_pa", 0)
                );
            }
            let _ = writeln!(
                s,
                "\nPaper: a/r_p 0.002-0.02 (ice), 0.005-0.09 (silicate); v0 below ~10 cm/s for \
                 phi_p < 0.6; r_bounce <= 130 um; P_c ~ 100 Pa.\n"
            );
        }
        Err(e) => {
            let _ = writeln!(s, "Not available: {e}\n");
        }
    }

    let mut versions: Vec<&str> = x
        .points
        .iter()
        .map(|p| match p.code_version.as_str() {
            "" => "unknown (not recorded)",
            v => v,
        })
        .collect();
    versions.sort_unstable();
    versions.dedup();
    let _ = writeln!(s, "## Provenance\n");
    match versions.as_slice() {
        [one] => {
            let _ = writeln!(s, "Every point was computed by `{one}`.\n");
        }
        many => {
            let _ = writeln!(
                s,
                "**The points come from {} code versions** (a sweep resumed or merged across \
                 code changes): {}. Rerun into a fresh folder for a single-version result.\n",
                many.len(),
                many.iter()
                    .map(|v| format!("`{v}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }

    let _ = writeln!(s, "## Cost\n");
    let work_wall: f64 = x.points.iter().map(|p| p.wall_s).sum::<f64>()
        + x.pebbles.iter().map(|p| p.info.wall_s).sum::<f64>();
    let _ = writeln!(
        s,
        "- {} invocation(s), {:.1} s wall time in total (summed over shards)\n\
         - {:.1} s of wall time inside the units of work (pebbles and collisions, summed; \
         parallel units overlap)\n\
         - {:.3e} monomer-steps integrated (collisions: monomers x steps; preparation: as the \
         stages report)",
        x.runs.len(),
        x.wall_s,
        work_wall,
        x.monomer_steps
    );
    s
}
