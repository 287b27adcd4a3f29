//! The report's figures as SVG (plotters' pure-Rust SVG backend: no fonts or system libraries).
//!
//! Logarithmic axes are drawn as linear axes over log10 of the data with `10^x` tick labels;
//! that keeps one chart type for every panel, and zero or negative values (which a log axis
//! cannot show) are dropped explicitly rather than by the backend.

use std::path::Path;

use plotters::prelude::*;

/// One series of markers with vertical error bars.
#[derive(Debug, Clone)]
pub struct Markers {
    /// Legend text.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// Circles (fiducial pebbles) or crosses (eight-cell pebbles), as in the paper.
    pub cross: bool,
    /// (x, y, y_low, y_high).
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// One line.
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend text (empty: no legend entry).
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// Stroke width (px).
    pub width: u32,
    /// (x, y).
    pub points: Vec<(f64, f64)>,
}

/// One panel.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Caption.
    pub title: String,
    /// Markers.
    pub markers: Vec<Markers>,
    /// Lines.
    pub lines: Vec<Line>,
}

/// Axes shared by the panels of a figure.
#[derive(Debug, Clone)]
pub struct Axes {
    /// x label.
    pub x_label: String,
    /// y label.
    pub y_label: String,
    /// log10 x axis.
    pub x_log: bool,
    /// log10 y axis.
    pub y_log: bool,
    /// Legend in the lower right instead of the upper left (for curves that rise to the
    /// upper left corner, like the connection counts).
    pub legend_lower_right: bool,
}

/// Light to dark colour for the i-th of n filling factors (the paper's convention).
pub fn shade(base: (u8, u8, u8), i: usize, n: usize) -> RGBColor {
    let t = if n <= 1 {
        1.0
    } else {
        0.35 + 0.65 * i as f64 / (n - 1) as f64
    };
    let mix = |c: u8| (255.0 - (255.0 - f64::from(c)) * t).round() as u8;
    RGBColor(mix(base.0), mix(base.1), mix(base.2))
}

fn tr(v: f64, log: bool) -> Option<f64> {
    if log {
        (v > 0.0 && v.is_finite()).then(|| v.log10())
    } else {
        v.is_finite().then_some(v)
    }
}

fn fmt_tick(v: f64, log: bool) -> String {
    let x = if log { 10f64.powf(v) } else { v };
    if x == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&x.abs()) {
        return format!("{x:.1e}");
    }
    // Three significant digits: log ticks fall on non-round values, and more digits are noise.
    let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The data range of all panels in plot coordinates, padded.
fn bounds(panels: &[Panel], axes: &Axes) -> ((f64, f64), (f64, f64)) {
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for p in panels {
        for m in &p.markers {
            for &(x, y, lo, hi) in &m.points {
                if let (Some(x), Some(y)) = (tr(x, axes.x_log), tr(y, axes.y_log)) {
                    xs.push(x);
                    ys.push(y);
                    ys.extend(tr(lo, axes.y_log));
                    ys.extend(tr(hi, axes.y_log));
                }
            }
        }
        for l in &p.lines {
            for &(x, y) in &l.points {
                if let (Some(x), Some(y)) = (tr(x, axes.x_log), tr(y, axes.y_log)) {
                    xs.push(x);
                    ys.push(y);
                }
            }
        }
    }
    let span = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !lo.is_finite() {
            return (0.0, 1.0);
        }
        let pad = ((hi - lo) * 0.06).max(0.05);
        (lo - pad, hi + pad)
    };
    (span(&xs), span(&ys))
}

/// Errors drawing a figure (plotters' errors are generic over the backend; keep their text).
#[derive(Debug, thiserror::Error)]
#[error("figure {path}: {message}")]
pub struct FigureError {
    /// The file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

/// Draws `panels` side by side into an SVG file.
pub fn draw(path: &Path, title: &str, axes: &Axes, panels: &[Panel]) -> Result<(), FigureError> {
    let err = |e: &dyn std::fmt::Display| FigureError {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let n = panels.len().max(1) as u32;
    let root = SVGBackend::new(path, (560 * n, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(title, ("sans-serif", 20))
        .map_err(|e| err(&e))?;
    let ((x0, x1), (y0, y1)) = bounds(panels, axes);
    let areas = root.split_evenly((1, n as usize));
    for (area, panel) in areas.iter().zip(panels) {
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        let (xl, yl) = (axes.x_log, axes.y_log);
        chart
            .configure_mesh()
            .x_desc(axes.x_label.as_str())
            .y_desc(axes.y_label.as_str())
            .x_label_formatter(&|v| fmt_tick(*v, xl))
            .y_label_formatter(&|v| fmt_tick(*v, yl))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| err(&e))?;
        let mut any_label = false;
        for l in &panel.lines {
            let pts: Vec<(f64, f64)> = l
                .points
                .iter()
                .filter_map(|&(x, y)| Some((tr(x, xl)?, tr(y, yl)?)))
                .collect();
            let color = l.color;
            let s = chart
                .draw_series(LineSeries::new(pts, color.stroke_width(l.width)))
                .map_err(|e| err(&e))?;
            if !l.label.is_empty() {
                any_label = true;
                s.label(l.label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            }
        }
        for m in &panel.markers {
            let color = m.color;
            let pts: Vec<(f64, f64, f64, f64)> = m
                .points
                .iter()
                .filter_map(|&(x, y, lo, hi)| {
                    let (x, y) = (tr(x, xl)?, tr(y, yl)?);
                    Some((x, y, tr(lo, yl).unwrap_or(y), tr(hi, yl).unwrap_or(y)))
                })
                .collect();
            // Error bars as plain segments: plotters' ErrorBar element needs a feature this
            // workspace does not enable.
            for &(x, _, lo, hi) in &pts {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(x, lo), (x, hi)],
                        color.stroke_width(1),
                    )))
                    .map_err(|e| err(&e))?;
            }
            let s = if m.cross {
                chart
                    .draw_series(
                        pts.iter()
                            .map(|&(x, y, _, _)| Cross::new((x, y), 5, color.stroke_width(2))),
                    )
                    .map_err(|e| err(&e))?
            } else {
                chart
                    .draw_series(
                        pts.iter()
                            .map(|&(x, y, _, _)| Circle::new((x, y), 4, color.filled())),
                    )
                    .map_err(|e| err(&e))?
            };
            if !m.label.is_empty() {
                any_label = true;
                if m.cross {
                    s.label(m.label.as_str())
                        .legend(move |(x, y)| Cross::new((x + 9, y), 5, color.stroke_width(2)));
                } else {
                    s.label(m.label.as_str())
                        .legend(move |(x, y)| Circle::new((x + 9, y), 4, color.filled()));
                }
            }
        }
        if any_label {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.4))
                .position(if axes.legend_lower_right {
                    SeriesLabelPosition::LowerRight
                } else {
                    SeriesLabelPosition::UpperLeft
                })
                .label_font(("sans-serif", 11))
                .draw()
                .map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_log_log_panels_with_markers_and_lines() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.svg");
        let panel = Panel {
            title: "ice".into(),
            markers: vec![Markers {
                label: "phi_s = 0.1".into(),
                color: shade((0, 60, 200), 0, 2),
                cross: false,
                points: vec![
                    (200.0, 0.1, 0.09, 0.11),
                    (2000.0, 0.3, 0.25, 0.35),
                    (0.0, 1.0, 1.0, 1.0),
                ],
            }],
            lines: vec![Line {
                label: "model".into(),
                color: BLACK,
                width: 2,
                points: vec![(100.0, 0.05), (3000.0, 0.4)],
            }],
        };
        let axes = Axes {
            x_label: "v0 (cm/s)".into(),
            y_label: "a/r_p".into(),
            x_log: true,
            y_log: true,
            legend_lower_right: false,
        };
        draw(&path, "Fig. 4", &axes, &[panel.clone(), panel]).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.contains("<svg") && svg.contains("Fig. 4") && svg.contains("phi_s = 0.1"));
    }
}
