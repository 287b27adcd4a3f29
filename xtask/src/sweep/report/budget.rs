//! The energy-budget figure and table: where each collision's impact energy went, as fractions
//! against v0, one panel per material and phi_s (collision-sim's summary.json `energy_budget`,
//! docs/collisions.md "Energy budget").

use std::fmt::Write as _;
use std::path::Path;

use collision_sim::budget::BudgetParts;
use plotters::style::RGBColor;

use super::super::config::SweepConfig;
use super::super::plot::{self, Axes, Line, Markers, Panel};
use super::super::records::PointResult;
use super::super::store::{self, Store};
use super::figures::Figs;

/// File of the per-point budget table under `results/`.
pub(super) const TABLE_FILE: &str = "energy_budget.csv";

/// (label, colour, fraction) of each channel drawn.
type Channel = (&'static str, RGBColor, fn(&BudgetParts) -> f64);

const CHANNELS: [Channel; 8] = [
    ("rolling", RGBColor(0, 60, 190), |b| b.dissipated_rolling),
    ("twisting", RGBColor(0, 150, 160), |b| b.dissipated_twisting),
    ("sliding", RGBColor(120, 0, 150), |b| b.dissipated_sliding),
    ("breaking", RGBColor(190, 40, 0), |b| b.dissipated_breaking),
    ("damping", RGBColor(120, 120, 120), |b| b.dissipated_damping),
    ("stored normal change", RGBColor(0, 130, 60), |b| {
        b.stored_normal_change
    }),
    ("stored spring change", RGBColor(200, 140, 0), |b| {
        b.stored_tangential_change
    }),
    ("final kinetic", RGBColor(0, 0, 0), |b| {
        b.final_kinetic_bulk + b.final_kinetic_internal
    }),
];

/// The budget fractions of point `p`, read from its summary.json.
fn fractions(store: &Store, p: &PointResult) -> Result<(BudgetParts, f64), String> {
    let path = store
        .point_dir(&p.id)
        .join(collision_sim::output::SUMMARY_FILE);
    let v: serde_json::Value = store::read_json(&path).map_err(|e| e.to_string())?;
    let b = v.get("energy_budget").ok_or_else(|| {
        format!(
            "{}: no energy_budget (written before collision-sim had one)",
            path.display()
        )
    })?;
    let parts = serde_json::from_value(b["parts_fraction"].clone())
        .map_err(|e| format!("{}: energy_budget: {e}", path.display()))?;
    Ok((
        parts,
        b["closure_error_fraction"].as_f64().unwrap_or(f64::NAN),
    ))
}

/// Draws `fig_energy_budget.svg` and writes `results/energy_budget.csv`; points without a
/// budget go to `notes` and are left out.
pub(super) fn draw(
    store: &Store,
    cfg: &SweepConfig,
    points: &[PointResult],
    report: &Path,
    results: &Path,
    figs: &mut Figs,
    notes: &mut Vec<String>,
) {
    let mut csv = String::from(
        "id,material,phi_s,v0_cm_s,orientation,rolling_fraction,twisting_fraction,\
         sliding_fraction,breaking_fraction,damping_fraction,stored_normal_change_fraction,\
         stored_tangential_change_fraction,final_kinetic_bulk_fraction,\
         final_kinetic_internal_fraction,closure_error_fraction\n",
    );
    let mut panels = Vec::new();
    for mg in &cfg.materials {
        let name = &mg.material.name;
        for &phi in &mg.phi_s {
            let mut rows: Vec<(f64, BudgetParts)> = Vec::new();
            for p in points
                .iter()
                .filter(|p| &p.material == name && p.phi_s == phi)
            {
                match fractions(store, p) {
                    Ok((b, closure)) => {
                        let _ = writeln!(
                            csv,
                            "{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.3e}",
                            p.id,
                            name,
                            phi,
                            p.v0_cm_s,
                            p.orientation,
                            b.dissipated_rolling,
                            b.dissipated_twisting,
                            b.dissipated_sliding,
                            b.dissipated_breaking,
                            b.dissipated_damping,
                            b.stored_normal_change,
                            b.stored_tangential_change,
                            b.final_kinetic_bulk,
                            b.final_kinetic_internal,
                            closure
                        );
                        rows.push((p.v0_cm_s, b));
                    }
                    Err(e) => notes.push(e),
                }
            }
            if rows.is_empty() {
                continue;
            }
            rows.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut panel = Panel {
                title: format!("{name}, phi_s = {phi}"),
                ..Panel::default()
            };
            for (label, color, get) in CHANNELS {
                let pts: Vec<(f64, f64)> = rows.iter().map(|(v, b)| (*v, get(b))).collect();
                // Channels that stay at zero (damping at k_n = 0) would only crowd the legend.
                if pts.iter().all(|&(_, y)| y == 0.0) {
                    continue;
                }
                panel.markers.push(Markers {
                    label: String::new(),
                    color,
                    cross: false,
                    points: pts.iter().map(|&(x, y)| (x, y, y, y)).collect(),
                });
                panel.lines.push(Line {
                    label: label.to_string(),
                    color,
                    width: 2,
                    points: pts,
                });
            }
            panels.push(panel);
        }
    }
    let table = results.join(TABLE_FILE);
    if let Err(e) = store::write_atomic(&table, csv.as_bytes()) {
        notes.push(e.to_string());
    }
    if panels.is_empty() {
        notes.push("energy-budget figure not drawn: no point has an energy_budget".into());
        return;
    }
    let file = "fig_energy_budget.svg";
    let axes = Axes {
        x_label: "v0 (cm/s)".into(),
        y_label: "fraction of the impact energy".into(),
        x_log: true,
        y_log: false,
        legend_lower_right: false,
    };
    match plot::draw(
        &report.join(file),
        "Energy budget: where the impact kinetic energy went",
        &axes,
        &panels,
    ) {
        Ok(()) => figs.push((
            file.to_string(),
            format!(
                "Energy budget: fractions of the impact energy 1/2 mu v0^2 dissipated by rolling, \
                 twisting, sliding, breaking and damping, the change of stored normal (negative: \
                 new contacts bind) and spring energy, and the final kinetic energy, against v0 \
                 (the sum is 1 plus the pebbles' initial internal kinetic energy, within the \
                 ledger error; table: `results/{TABLE_FILE}`)."
            ),
        )),
        Err(e) => notes.push(e.to_string()),
    }
}
