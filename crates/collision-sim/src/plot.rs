//! The paper's Fig. 3 view: monomers (blue) and contact points (orange) projected on the y-z
//! plane, with the pebble-radius circle (blue, paper Eq. 11) and the contact-surface circle
//! (orange, paper Eq. 9), both about the origin. SVG through plotters' pure-Rust backend.

use glam::DVec3;
use plotters::prelude::*;

use crate::measure::ContactPoint;

const MONOMER_BLUE: RGBColor = RGBColor(31, 119, 180);
const CONTACT_ORANGE: RGBColor = RGBColor(255, 127, 14);

/// Draws the Fig. 3 view as an SVG document. Lengths are shown in µm.
pub fn fig3_svg(
    positions_cm: &[DVec3],
    points: &[ContactPoint],
    r_p_cm: f64,
    a_cm: f64,
    title: &str,
) -> Result<String, String> {
    let um = 1e4; // cm -> µm
    let extent = positions_cm
        .iter()
        .map(|p| p.y.abs().max(p.z.abs()))
        .fold(r_p_cm, f64::max)
        * um
        * 1.08;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (720, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(54)
            .build_cartesian_2d(-extent..extent, -extent..extent)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("y (µm)")
            .y_desc("z (µm)")
            .draw()
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(
                positions_cm
                    .iter()
                    .map(|p| Circle::new((p.y * um, p.z * um), 2, MONOMER_BLUE.mix(0.45).filled())),
            )
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(points.iter().map(|c| {
                let p = c.position_cm;
                Circle::new((p.y * um, p.z * um), 3, CONTACT_ORANGE.filled())
            }))
            .map_err(|e| e.to_string())?
            .label(format!("contact points (N_con = {})", points.len()))
            .legend(|(x, y)| Circle::new((x, y), 3, CONTACT_ORANGE.filled()));
        let circle = |r: f64| {
            (0..=240).map(move |k| {
                let t = k as f64 / 240.0 * std::f64::consts::TAU;
                (r * um * t.cos(), r * um * t.sin())
            })
        };
        chart
            .draw_series(LineSeries::new(
                circle(r_p_cm),
                MONOMER_BLUE.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(format!("r_p = {:.3} µm", r_p_cm * um))
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], MONOMER_BLUE.stroke_width(2))
            });
        if a_cm > 0.0 {
            chart
                .draw_series(LineSeries::new(
                    circle(a_cm),
                    CONTACT_ORANGE.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label(format!("a = {:.3} µm", a_cm * um))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], CONTACT_ORANGE.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_has_both_circles_and_all_points() {
        let pos: Vec<DVec3> = (0..50)
            .map(|k| DVec3::new(0.0, (k as f64).sin() * 3e-5, (k as f64).cos() * 3e-5))
            .collect();
        let pts = vec![
            ContactPoint {
                i: 0,
                j: 60,
                position_cm: DVec3::new(0.0, 1e-5, 0.0),
            },
            ContactPoint {
                i: 1,
                j: 61,
                position_cm: DVec3::new(0.0, -1e-5, 0.0),
            },
        ];
        let svg = fig3_svg(&pos, &pts, 3e-5, 1e-5, "test").unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..80.min(svg.len())]);
        assert!(svg.contains("r_p = 0.300 µm") && svg.contains("a = 0.100 µm"));
        assert!(svg.matches("<circle").count() >= 52);
        assert!(svg.contains("polyline"));
    }
}
