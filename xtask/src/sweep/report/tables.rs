//! The report's tables: `results/points.csv`, `results/fit-data.csv` and the Markdown of
//! `report/index.md` (fitted constants, every point, prepared pebbles, 67P, provenance, cost).

use std::fmt::Write as _;
use std::path::Path;

use super::super::config::SweepConfig;
use super::super::records::{PebbleRecord, PointResult, RunRecord};
use super::super::stages::{FitDatum, Stages};
use super::super::store;
use super::figures::Figs;
use super::fits::Fits;

/// Writes `results/points.csv`: one row per point, every measurement.
pub(super) fn write_points_csv(path: &Path, points: &[PointResult]) -> Result<(), String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "id",
        "material",
        "phi_s",
        "pebble_kind",
        "realization",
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
            p.realization.to_string(),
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

/// Writes `results/fit-data.csv`: the points that enter the fits.
pub(super) fn write_fit_csv(path: &Path, data: &[FitDatum]) -> Result<(), String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for d in data {
        w.serialize(d).map_err(|e| e.to_string())?;
    }
    let bytes = w.into_inner().map_err(|e| e.to_string())?;
    store::write_atomic(path, &bytes).map_err(|e| e.to_string())
}

/// The model's a/r_p at each point's v0 (Eqs. 6 and 14 at the fitted C), for the table.
pub(super) fn model_at(
    cfg: &SweepConfig,
    points: &[PointResult],
    stages: &dyn Stages,
    c: f64,
    c_con: f64,
) -> Vec<Option<f64>> {
    points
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
        .collect()
}

/// Everything `index.md` shows.
pub(super) struct IndexInputs<'a> {
    pub(super) cfg: &'a SweepConfig,
    pub(super) points: &'a [PointResult],
    pub(super) model_at: &'a [Option<f64>],
    pub(super) pebbles: &'a [PebbleRecord],
    pub(super) runs: &'a [RunRecord],
    pub(super) fits: &'a Fits,
    pub(super) data_len: usize,
    pub(super) no_contact: usize,
    pub(super) figs: &'a Figs,
    pub(super) notes: &'a [String],
    pub(super) comet: &'a Result<serde_json::Value, String>,
    pub(super) c: f64,
    pub(super) c_con: f64,
    pub(super) wall_s: f64,
    pub(super) monomer_steps: f64,
}

/// The Markdown of `report/index.md`.
pub(super) fn index_md(x: IndexInputs<'_>) -> String {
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
    s.push_str(&super::intervals::fits_table(x.fits, x.no_contact));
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
        "| material | phi_s | pebble | realization | v0 (cm/s) | outcome | a/r_p | err | model | N_con | N_con (r_p/r0)^-2 | r_p (um) | monomers | steps | wall (s) |"
    );
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for (p, model) in x.points.iter().zip(x.model_at) {
        let m = &p.measure;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {:.4} | {:.4} | {} | {} | {:.4} | {:.3} | {} | {} | {:.1} |",
            p.material,
            p.phi_s,
            p.pebble_kind.tag(),
            p.realization,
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

    s.push_str(&super::intervals::scatter_md(x.points));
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
