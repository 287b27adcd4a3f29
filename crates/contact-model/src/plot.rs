//! SVG figures with plotters (pure-Rust SVG backend), rendered to memory and written atomically:
//! the model curves of the paper's Fig. 4, the sigma^2(C) curve of Fig. 8 and the power-law
//! comparison of Fig. 9.

use std::path::Path;

use plotters::prelude::*;

use crate::data::FitPoint;
use crate::error::ModelError;
use crate::fit::{log_grid, FitResult};
use crate::model::{ContactModel, Model};
use jkr_contact::io::write_atomically;
use jkr_contact::Material;

const SIZE: (u32, u32) = (800, 600);

fn draw_err(path: &Path, e: impl std::fmt::Display) -> ModelError {
    ModelError::Output {
        path: path.display().to_string(),
        detail: format!("drawing failed: {e}"),
    }
}

/// Light to dark blue for phi_s = 0.1 .. 0.4, as in the paper's figures.
fn shade(i: usize, n: usize) -> RGBColor {
    let f = if n > 1 {
        i as f64 / (n - 1) as f64
    } else {
        1.0
    };
    let l = |a: f64, b: f64| (a + (b - a) * f) as u8;
    RGBColor(l(140.0, 8.0), l(190.0, 48.0), l(240.0, 107.0))
}

/// Fig. 4 (model 1) or Fig. 10 right (model 2): a/r_p against v0 from the model (Eqs. 6 and 14,
/// or A3-A4) for each phi_s at constant `c`, with the data points of this material (if any) as
/// circles. Saturated points are drawn at their limiting a/r_p.
pub fn plot_model_curves(
    material: &Material,
    phi_s_list: &[f64],
    model: Model,
    c: f64,
    data: &[FitPoint],
    path: &Path,
) -> Result<(), ModelError> {
    let models = phi_s_list
        .iter()
        .map(|&p| ContactModel::new(material, p)?.with_model_and_c(model, c))
        .collect::<Result<Vec<_>, _>>()?;
    let label = match model {
        Model::One => format!("C = {c}"),
        Model::Two => format!("model 2, C_2 = {c}"),
    };
    let v0s = log_grid(1.0, 1e4, 300);
    let mut curves = Vec::new();
    for m in &models {
        let mut pts = Vec::new();
        for &v in &v0s {
            pts.push((v, m.contact(v)?.a_over_rp));
        }
        curves.push(pts);
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{}: model a/r_p(v0), {label}", material.name),
                ("sans-serif", 22),
            )
            .margin(15)
            .margin_right(45)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d((1.0f64..1e4).log_scale(), (1e-2f64..1.2).log_scale())
            .map_err(|e| draw_err(path, e))?;
        chart
            .configure_mesh()
            .x_desc("v0 (cm/s)")
            .y_desc("a / r_p")
            .draw()
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series(LineSeries::new(
                [(1.0, 1.0), (1e4, 1.0)],
                BLACK.stroke_width(1),
            ))
            .map_err(|e| draw_err(path, e))?;
        for (i, (pts, &phi)) in curves.into_iter().zip(phi_s_list).enumerate() {
            let col = shade(i, phi_s_list.len());
            chart
                .draw_series(LineSeries::new(pts, col.stroke_width(2)))
                .map_err(|e| draw_err(path, e))?
                .label(format!("phi_s = {phi}"))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], col.stroke_width(2)));
            let own = data
                .iter()
                .filter(|d| d.material == *material && (d.phi_s - phi).abs() < 1e-9);
            chart
                .draw_series(
                    own.map(|d| Circle::new((d.v0_cm_s, d.a_over_rp), 4, col.stroke_width(1))),
                )
                .map_err(|e| draw_err(path, e))?;
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(|e| draw_err(path, e))?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    write_atomically(path, svg.as_bytes()).map_err(Into::into)
}

/// Fig. 6: N_con (r_p/r0)^-2 against a/r_p from Eq. 15 (phi_e from Eq. 6 at `c`) for each phi_s,
/// with the data points of this material (if any) as circles.
pub fn plot_n_con(
    material: &Material,
    phi_s_list: &[f64],
    c: f64,
    c_con: f64,
    data: &[FitPoint],
    path: &Path,
) -> Result<(), ModelError> {
    let mut curves = Vec::new();
    for &phi in phi_s_list {
        let m = ContactModel::new(material, phi)?
            .with_c(c)?
            .with_c_con(c_con)?;
        let x_max = m.saturation().a_over_rp_max;
        let mut pts = Vec::new();
        for x in log_grid(1e-2, x_max, 200) {
            pts.push((x, m.n_con_norm(x)?));
        }
        curves.push(pts);
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "{}: N_con (r_p/r0)^-2, C = {c}, C_con = {c_con}",
                    material.name
                ),
                ("sans-serif", 22),
            )
            .margin(15)
            .margin_right(45)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d((1e-2f64..1.0).log_scale(), (1e-5f64..1.0).log_scale())
            .map_err(|e| draw_err(path, e))?;
        chart
            .configure_mesh()
            .x_desc("a / r_p")
            .y_desc("N_con (r_p/r0)^-2")
            .draw()
            .map_err(|e| draw_err(path, e))?;
        for (i, (pts, &phi)) in curves.into_iter().zip(phi_s_list).enumerate() {
            let col = shade(i, phi_s_list.len());
            chart
                .draw_series(LineSeries::new(pts, col.stroke_width(2)))
                .map_err(|e| draw_err(path, e))?
                .label(format!("phi_s = {phi}"))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], col.stroke_width(2)));
            let own = data.iter().filter(|d| {
                d.material == *material && (d.phi_s - phi).abs() < 1e-9 && d.n_con_norm > 0.0
            });
            chart
                .draw_series(
                    own.map(|d| Circle::new((d.a_over_rp, d.n_con_norm), 4, col.stroke_width(1))),
                )
                .map_err(|e| draw_err(path, e))?;
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(|e| draw_err(path, e))?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    write_atomically(path, svg.as_bytes()).map_err(Into::into)
}

/// Fig. 8 (and 7, 10): sigma^2 against the fitted constant, with the minimum marked.
pub fn plot_sigma2_curve(fit: &FitResult, path: &Path) -> Result<(), ModelError> {
    plot_sigma2_curve_with_interval(fit, None, path)
}

/// As [`plot_sigma2_curve`], with the 95 % interval [low, high] of the constant (bootstrap,
/// docs/contact-model.md §7) drawn as a shaded band, if given.
pub fn plot_sigma2_curve_with_interval(
    fit: &FitResult,
    interval: Option<[f64; 2]>,
    path: &Path,
) -> Result<(), ModelError> {
    if fit.curve.len() < 2 {
        return Err(ModelError::Output {
            path: path.display().to_string(),
            detail: "the sigma^2 curve has fewer than two points".into(),
        });
    }
    let (c_lo, c_hi) = (fit.curve[0][0], fit.curve[fit.curve.len() - 1][0]);
    let s_max = fit.curve.iter().map(|p| p[1]).fold(0.0f64, f64::max);
    let s_min = fit.curve.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
    let (y_lo, y_hi) = ((s_min * 0.5).max(1e-12), s_max * 2.0);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let name = fit.what.name();
        let mut chart = ChartBuilder::on(&root)
            .caption(
                if fit.n_points > 0 {
                    format!(
                        "sigma^2({name}): minimum {:.3} at {name} = {:.4} ({} points)",
                        fit.sigma2_min, fit.best, fit.n_points
                    )
                } else {
                    format!(
                        "sigma^2({name}): minimum {:.3} at {name} = {:.4}",
                        fit.sigma2_min, fit.best
                    )
                },
                ("sans-serif", 20),
            )
            .margin(15)
            .margin_right(45)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d((c_lo..c_hi).log_scale(), (y_lo..y_hi).log_scale())
            .map_err(|e| draw_err(path, e))?;
        chart
            .configure_mesh()
            .x_desc(name)
            .y_desc("sigma^2")
            .draw()
            .map_err(|e| draw_err(path, e))?;
        if let Some([lo, hi]) = interval {
            let (lo, hi) = (lo.clamp(c_lo, c_hi), hi.clamp(c_lo, c_hi));
            chart
                .draw_series([Rectangle::new(
                    [(lo, y_lo), (hi, y_hi)],
                    RED.mix(0.15).filled(),
                )])
                .map_err(|e| draw_err(path, e))?
                .label(format!("95% interval [{lo:.3}, {hi:.3}]"))
                .legend(|(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], RED.mix(0.15).filled())
                });
            chart
                .configure_series_labels()
                .background_style(WHITE)
                .border_style(BLACK)
                .draw()
                .map_err(|e| draw_err(path, e))?;
        }
        chart
            .draw_series(LineSeries::new(
                fit.curve.iter().map(|p| (p[0], p[1])),
                BLUE.stroke_width(2),
            ))
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series([Circle::new((fit.best, fit.sigma2_min), 6, RED.filled())])
            .map_err(|e| draw_err(path, e))?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    write_atomically(path, svg.as_bytes()).map_err(Into::into)
}

/// Fig. 9: the full model, the corrected small-v0 power law and the paper's printed Appendix D
/// law (top), and the relative errors of both laws against the model (bottom). Circles mark the
/// paper's validity bound v0 = sqrt(4 pi E_roll/(3 m0)) phi_s.
pub fn plot_power_law(
    material: &Material,
    phi_s_list: &[f64],
    c: f64,
    path: &Path,
) -> Result<(), ModelError> {
    let v0s = log_grid(1e-2, 1e4, 300);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let (top, bottom) = root.split_vertically(560);
        let mut up = ChartBuilder::on(&top)
            .caption(
                format!(
                    "{}: model (solid), corrected power law (dashed), paper Eq. D4 (dotted)",
                    material.name
                ),
                ("sans-serif", 18),
            )
            .margin(15)
            .margin_right(45)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d((1e-2f64..1e4).log_scale(), (1e-3f64..3.0).log_scale())
            .map_err(|e| draw_err(path, e))?;
        up.configure_mesh()
            .y_desc("a / r_p")
            .draw()
            .map_err(|e| draw_err(path, e))?;
        let mut low = ChartBuilder::on(&bottom)
            .margin(15)
            .margin_right(45)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d((1e-2f64..1e4).log_scale(), (1e-4f64..10.0).log_scale())
            .map_err(|e| draw_err(path, e))?;
        low.configure_mesh()
            .x_desc("v0 (cm/s)")
            .y_desc("|relative error|")
            .draw()
            .map_err(|e| draw_err(path, e))?;
        for (i, &phi) in phi_s_list.iter().enumerate() {
            let m = ContactModel::new(material, phi)?.with_c(c)?;
            let col = shade(i, phi_s_list.len());
            let mut full = Vec::new();
            let mut law = Vec::new();
            let mut paper = Vec::new();
            for &v in &v0s {
                let x = m.contact(v)?.a_over_rp;
                full.push((v, x));
                law.push((v, m.power_law_a_over_rp(v)?));
                paper.push((v, m.paper_power_law_a_over_rp(v)?));
            }
            let err = |l: &[(f64, f64)]| -> Vec<(f64, f64)> {
                l.iter()
                    .zip(&full)
                    .map(|(&(v, y), &(_, x))| (v, ((y - x) / x).abs().max(1e-4)))
                    .collect()
            };
            let (law_err, paper_err) = (err(&law), err(&paper));
            let map = |e| draw_err(path, e);
            up.draw_series(LineSeries::new(full, col.stroke_width(2)))
                .map_err(map)?
                .label(format!("phi_s = {phi}"))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], col.stroke_width(2)));
            up.draw_series(DashedLineSeries::new(law, 6, 4, col.stroke_width(1)))
                .map_err(|e| draw_err(path, e))?;
            up.draw_series(DashedLineSeries::new(paper, 2, 3, col.stroke_width(1)))
                .map_err(|e| draw_err(path, e))?;
            let v_valid = m.paper_power_law_validity_cm_s();
            let x_valid = m.contact(v_valid)?.a_over_rp;
            up.draw_series([Circle::new((v_valid, x_valid), 5, col.filled())])
                .map_err(|e| draw_err(path, e))?;
            low.draw_series(DashedLineSeries::new(law_err, 6, 4, col.stroke_width(2)))
                .map_err(|e| draw_err(path, e))?;
            low.draw_series(DashedLineSeries::new(paper_err, 2, 3, col.stroke_width(2)))
                .map_err(|e| draw_err(path, e))?;
        }
        up.configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(|e| draw_err(path, e))?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    write_atomically(path, svg.as_bytes()).map_err(Into::into)
}
