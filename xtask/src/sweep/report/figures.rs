//! The report's figures: the paper's Figs. 4, 5 and 6 drawn from the point results, the
//! sigma^2 curves of Fig. 8 from contact-model, and PNG copies of every SVG.

use std::path::Path;

use super::super::config::SweepConfig;
use super::super::grid::PebbleKind;
use super::super::plot::{self, Axes, Line, Markers, Panel};
use super::super::records::{self, PointResult};
use super::super::stages::Stages;
use super::super::store::Store;
use super::fits::Fits;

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

/// (file name, caption) of each figure drawn.
pub(super) type Figs = Vec<(String, String)>;

/// Draws Figs. 4, 5, 6 and 8 into `report`; what could not be drawn goes to `notes`.
#[allow(clippy::too_many_arguments)]
pub(super) fn draw_figures(
    store: &Store,
    cfg: &SweepConfig,
    points: &[PointResult],
    fits: &Fits,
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
            let color = plot::shade(base_color(mi), pi, n_phi);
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
        |file: &str, caption: &str, title: &str, axes: Axes, panels: &[Panel]| match plot::draw(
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

/// PNG copies beside the SVGs, for documents and viewers without SVG support; each caption
/// names its PNG.
pub(super) fn png_copies(report: &Path, figs: &mut Figs, notes: &mut Vec<String>) {
    for (name, caption) in figs.iter_mut() {
        let svg = report.join(&*name);
        match super::super::png::svg_to_png(&svg, &svg.with_extension("png")) {
            Ok(()) => caption.push_str(&format!(
                " (PNG: `{}`)",
                Path::new(&*name).with_extension("png").display()
            )),
            Err(e) => notes.push(format!("PNG of {name}: {e}")),
        }
    }
}
