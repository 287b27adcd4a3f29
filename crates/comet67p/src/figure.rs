//! The paper's Fig. 7: four stacked panels against phi_p (a/r_p, v0, P_c,p with P_comp,
//! r_bounce), both compositions (blue ice, orange silicate), both ends of the T_agg range
//! (solid, dashed); P_comp dotted. SVG, written atomically.

use std::path::Path;

use plotters::prelude::*;

use crate::error::CometError;
use crate::inversion::{Inversion, InversionRow};
use crate::params::CometParams;
use crate::pebble::PebbleComposition;

/// Points per curve.
const CURVE_POINTS: usize = 161;

/// The paper's colours: matplotlib's default blue and orange.
fn colour(c: PebbleComposition) -> RGBColor {
    match c {
        PebbleComposition::Ice => RGBColor(0x1f, 0x77, 0xb4),
        PebbleComposition::Silicate => RGBColor(0xff, 0x7f, 0x0e),
    }
}

/// The curves of one composition.
struct Curves {
    composition: PebbleComposition,
    /// One table per T_agg (min, max).
    by_t_agg: Vec<(f64, Vec<InversionRow>)>,
}

fn figure_error(e: impl std::fmt::Display) -> CometError {
    CometError::Figure(e.to_string())
}

/// A log-axis range covering `values`, widened to whole decades.
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !(lo.is_finite() && hi > 0.0) {
        return 0.1..10.0;
    }
    10f64.powf(lo.log10().floor())..10f64.powf(hi.log10().ceil())
}

/// Log-axis tick labels only at 1, 2 and 5 times a power of ten (the minor ticks stay unlabelled).
fn log_tick_label(v: &f64) -> String {
    let mantissa = v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0, 10.0]
        .iter()
        .any(|m| (mantissa - m).abs() < 1e-6 * m)
    {
        format!("{v:.0e}")
    } else {
        String::new()
    }
}

/// Draws the figure as an SVG document.
pub fn render_svg(params: &CometParams) -> Result<String, CometError> {
    let mut curves = Vec::new();
    for composition in PebbleComposition::ALL {
        let inv = Inversion::new(params, composition)?;
        let by_t_agg = params
            .t_agg_range_pa()
            .into_iter()
            .map(|t| Ok((t, inv.table(t, CURVE_POINTS)?)))
            .collect::<Result<Vec<_>, CometError>>()?;
        curves.push(Curves {
            composition,
            by_t_agg,
        });
    }
    let x_lo = curves
        .iter()
        .flat_map(|c| c.by_t_agg.iter().flat_map(|(_, rows)| rows.first()))
        .map(|r| r.phi_p)
        .fold(f64::INFINITY, f64::min);
    let x_range = (x_lo - 0.01).max(0.0)..(params.phi_p_cap + 0.01);

    type Getter = fn(&InversionRow) -> f64;
    let panels: [(&str, Getter, Option<Getter>); 4] = [
        ("a / r_p", |r| r.a_over_rp, None),
        ("v0 (cm/s)", |r| r.v0_cm_s, None),
        (
            "P_c,p and P_comp (Pa)",
            |r| r.p_cp_pa,
            Some(|r| r.p_comp_pa),
        ),
        ("r_bounce (um)", |r| r.r_bounce_um, None),
    ];

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 1500)).into_drawing_area();
        root.fill(&WHITE).map_err(figure_error)?;
        let areas = root.split_evenly((4, 1));
        for (i, (area, (label, get, dotted))) in areas.iter().zip(panels).enumerate() {
            let all_rows = curves
                .iter()
                .flat_map(|c| c.by_t_agg.iter().flat_map(|(_, rows)| rows.iter()));
            let y_range = log_range(
                all_rows.flat_map(|r| std::iter::once(get(r)).chain(dotted.map(|d| d(r)))),
            );
            let mut chart = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .caption(
                    if i == 0 {
                        format!(
                            "{}: rho_bulk = {} g/cm^3, solid T_agg = {} Pa, dashed {} Pa, dotted P_comp",
                            params.name,
                            params.bulk_density_g_cm3,
                            params.t_agg_min_pa,
                            params.t_agg_max_pa
                        )
                    } else {
                        String::new()
                    },
                    ("sans-serif", 16),
                )
                .build_cartesian_2d(x_range.clone(), y_range.log_scale())
                .map_err(figure_error)?;
            chart
                .configure_mesh()
                .x_desc("phi_p")
                .y_desc(label)
                .y_label_formatter(&log_tick_label)
                .draw()
                .map_err(figure_error)?;
            for c in &curves {
                let col = colour(c.composition);
                for (k, (_, rows)) in c.by_t_agg.iter().enumerate() {
                    let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.phi_p, get(r))).collect();
                    let style = col.stroke_width(2);
                    let anno = if k == 0 {
                        chart
                            .draw_series(LineSeries::new(pts, style))
                            .map_err(figure_error)?
                    } else {
                        chart
                            .draw_series(DashedLineSeries::new(pts, 10, 6, style))
                            .map_err(figure_error)?
                    };
                    if i == 0 && k == 0 {
                        anno.label(format!("{} pebbles", c.composition))
                            .legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2))
                            });
                    }
                }
                if let (Some(d), Some((_, rows))) = (dotted, c.by_t_agg.first()) {
                    let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.phi_p, d(r))).collect();
                    chart
                        .draw_series(DashedLineSeries::new(pts, 2, 4, col.stroke_width(2)))
                        .map_err(figure_error)?;
                }
            }
            if i == 0 {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .position(SeriesLabelPosition::LowerLeft)
                    .draw()
                    .map_err(figure_error)?;
            }
        }
        root.present().map_err(figure_error)?;
    }
    Ok(svg)
}

/// Draws Fig. 7 into `path` (SVG).
pub fn write_figure(params: &CometParams, path: &Path) -> Result<(), CometError> {
    let svg = render_svg(params)?;
    jkr_contact::io::write_atomically(path, svg.as_bytes()).map_err(Into::into)
}
