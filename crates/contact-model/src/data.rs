//! The simulation-data file the fits read (written by the sweep): one row per collision.
//!
//! Schema (docs/contact-model.md §6): CSV with a header, or a JSON array of objects, with the keys
//! `material` (preset name or material JSON file), `phi_s`, `n_p` (monomers per pebble),
//! `v0_cm_s`, `a_over_rp`, `n_con` (contact points on the contact surface), `r_p_cm`, `r0_cm`.
//! Extra columns are ignored, so the sweep may add its own (seed, orientation, ...).

use std::collections::HashMap;
use std::path::Path;

use jkr_contact::Material;
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::model::PHI_MAX;
use crate::skip::{SkipCounts, SkipReason};

/// One simulated collision, as stored in the data file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DataRow {
    /// Material preset name (`ice`, `silicate`) or material JSON file path.
    pub material: String,
    /// Initial filling factor of the pebbles.
    pub phi_s: f64,
    /// Number of monomers per pebble.
    pub n_p: u64,
    /// Collision velocity (relative; each pebble moves at v0/2).
    pub v0_cm_s: f64,
    /// Measured contact radius over pebble radius, a_c,2d / a_c,3d (paper Eqs. 17 and 19).
    pub a_over_rp: f64,
    /// Number of contact points on the contact surface.
    pub n_con: f64,
    /// Measured pebble radius (cm).
    pub r_p_cm: f64,
    /// Monomer radius (cm).
    pub r0_cm: f64,
}

/// Which rows of a data file a fit uses (all bounds inclusive; `None` = no bound).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Selection {
    /// Only rows with v0 >= this.
    pub v0_min_cm_s: Option<f64>,
    /// Only rows with v0 <= this.
    pub v0_max_cm_s: Option<f64>,
    /// Only rows whose `material` equals this string.
    pub material: Option<String>,
    /// Only rows with n_p >= this.
    pub n_p_min: Option<u64>,
    /// Only rows with n_p <= this.
    pub n_p_max: Option<u64>,
    /// Only rows with |phi_s - this| <= 1e-9.
    pub phi_s: Option<f64>,
}

impl Selection {
    /// Whether `row` passes every bound.
    pub fn accepts(&self, row: &DataRow) -> bool {
        self.v0_min_cm_s.is_none_or(|v| row.v0_cm_s >= v)
            && self.v0_max_cm_s.is_none_or(|v| row.v0_cm_s <= v)
            && self.material.as_ref().is_none_or(|m| &row.material == m)
            && self.n_p_min.is_none_or(|n| row.n_p >= n)
            && self.n_p_max.is_none_or(|n| row.n_p <= n)
            && self.phi_s.is_none_or(|p| (row.phi_s - p).abs() <= 1e-9)
    }
}

/// One data point prepared for the fits: its material resolved, N_con normalised.
#[derive(Debug, Clone, PartialEq)]
pub struct FitPoint {
    /// The monomer material (E_roll and m0 enter Eq. 14).
    pub material: Material,
    /// Initial filling factor.
    pub phi_s: f64,
    /// Measured collision velocity.
    pub v0_cm_s: f64,
    /// Measured a/r_p.
    pub a_over_rp: f64,
    /// N_con (r_p/r0)^-2 from the data (the paper's Fig. 6 axis); may be 0.
    pub n_con_norm: f64,
}

fn data_err(path: &Path, detail: String) -> ModelError {
    ModelError::Data {
        path: path.display().to_string(),
        detail,
    }
}

/// Reads a data file (`.json`: array of objects; anything else: CSV with a header).
/// Errors: unreadable, malformed, or empty file.
pub fn read_rows(path: &Path) -> Result<Vec<DataRow>, ModelError> {
    let text = std::fs::read_to_string(path).map_err(|e| data_err(path, e.to_string()))?;
    let is_json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let rows: Vec<DataRow> = if is_json {
        serde_json::from_str(&text).map_err(|e| data_err(path, format!("malformed JSON: {e}")))?
    } else {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let mut rows = Vec::new();
        for (i, rec) in reader.deserialize().enumerate() {
            // Row numbers count the header as line 1.
            rows.push(
                rec.map_err(|e| data_err(path, format!("malformed CSV at line {}: {e}", i + 2)))?,
            );
        }
        rows
    };
    if rows.is_empty() {
        return Err(data_err(path, "no data rows".into()));
    }
    Ok(rows)
}

/// Why one row cannot enter a fit, with a note naming the row, the key, the value and its
/// allowed range; `row_no` is 1-based over the data rows.
fn check_row(row_no: usize, r: &DataRow) -> Option<(SkipReason, String)> {
    let checks: [(&str, f64, bool, &str, SkipReason); 6] = [
        (
            "phi_s",
            r.phi_s,
            r.phi_s > 0.0 && r.phi_s < PHI_MAX,
            "(0, phi_max = 0.74048)",
            SkipReason::OutOfRange,
        ),
        (
            "v0_cm_s",
            r.v0_cm_s,
            r.v0_cm_s > 0.0,
            "finite and > 0",
            SkipReason::OutOfRange,
        ),
        (
            "a_over_rp",
            r.a_over_rp,
            r.a_over_rp > 0.0,
            "(0, 1)",
            SkipReason::NoContact,
        ),
        (
            "a_over_rp",
            r.a_over_rp,
            r.a_over_rp < 1.0,
            "(0, 1)",
            SkipReason::AOverRpAtLeast1,
        ),
        (
            "n_con",
            r.n_con,
            r.n_con >= 0.0,
            "finite and >= 0",
            SkipReason::OutOfRange,
        ),
        (
            "r_p_cm",
            r.r_p_cm,
            r.r_p_cm > 0.0 && r.r0_cm > 0.0,
            "finite and > 0 (r0_cm too)",
            SkipReason::OutOfRange,
        ),
    ];
    for (name, value, ok, allowed, reason) in checks {
        let reason = if value.is_finite() {
            reason
        } else {
            SkipReason::NonFinite
        };
        if !ok || !value.is_finite() {
            return Some((
                reason,
                format!("row {row_no}: {name} = {value} is out of range: allowed {allowed}"),
            ));
        }
    }
    if !r.r0_cm.is_finite() {
        return Some((
            SkipReason::NonFinite,
            format!(
                "row {row_no}: r0_cm = {} is out of range: allowed finite and > 0",
                r.r0_cm
            ),
        ));
    }
    None
}

/// Optional columns of a data file beside the schema: `valid` (false: the sweep flagged the run;
/// the fits skip it) and `realization` (which independent BCCA cell the pebble came from; the
/// bootstrap resamples whole pebbles when it is present).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RowExtras {
    /// `valid` column: `true`/`false` (or 1/0); `None` when absent or empty.
    pub valid: Option<bool>,
    /// `realization` column (a non-negative integer); `None` when absent or empty.
    pub realization: Option<u64>,
}

fn parse_valid(text: &str) -> Option<Option<bool>> {
    match text.to_ascii_lowercase().as_str() {
        "" => Some(None),
        "true" | "1" | "yes" => Some(Some(true)),
        "false" | "0" | "no" => Some(Some(false)),
        _ => None,
    }
}

/// Reads the optional `valid` and `realization` columns (one entry per data row, in order).
/// Errors: the file does not parse, or a value that is not a boolean / a non-negative integer.
pub fn read_row_extras(path: &Path) -> Result<Vec<RowExtras>, ModelError> {
    let text = std::fs::read_to_string(path).map_err(|e| data_err(path, e.to_string()))?;
    let is_json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let bad = |row: usize, key: &str, v: &str| {
        data_err(
            path,
            format!(
                "row {row}: {key} = {v} is out of range: allowed {}",
                if key == "valid" {
                    "true, false, 1 or 0"
                } else {
                    "an integer >= 0"
                }
            ),
        )
    };
    let mut out = Vec::new();
    if is_json {
        let values: Vec<serde_json::Map<String, serde_json::Value>> =
            serde_json::from_str(&text)
                .map_err(|e| data_err(path, format!("malformed JSON: {e}")))?;
        for (i, obj) in values.iter().enumerate() {
            let valid = match obj.get("valid") {
                None | Some(serde_json::Value::Null) => None,
                Some(serde_json::Value::Bool(b)) => Some(*b),
                Some(v) => return Err(bad(i + 1, "valid", &v.to_string())),
            };
            let realization = match obj.get("realization") {
                None | Some(serde_json::Value::Null) => None,
                Some(v) => Some(
                    v.as_u64()
                        .ok_or_else(|| bad(i + 1, "realization", &v.to_string()))?,
                ),
            };
            out.push(RowExtras { valid, realization });
        }
    } else {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers = reader
            .headers()
            .map_err(|e| data_err(path, format!("malformed CSV header: {e}")))?
            .clone();
        let col = |name: &str| headers.iter().position(|h| h == name);
        let (i_valid, i_real) = (col("valid"), col("realization"));
        for (i, rec) in reader.records().enumerate() {
            let rec =
                rec.map_err(|e| data_err(path, format!("malformed CSV at line {}: {e}", i + 2)))?;
            let field = |c: Option<usize>| c.and_then(|c| rec.get(c)).unwrap_or("");
            let valid =
                parse_valid(field(i_valid)).ok_or_else(|| bad(i + 1, "valid", field(i_valid)))?;
            let realization = match field(i_real) {
                "" => None,
                t => Some(t.parse::<u64>().map_err(|_| bad(i + 1, "realization", t))?),
            };
            out.push(RowExtras { valid, realization });
        }
    }
    Ok(out)
}

/// Which pebble a fit point was measured on: the bootstrap's resampling unit (issue 18 §1).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PebbleKey {
    /// The stratum: material, phi_s (as written) and n_p; the design of the sweep.
    pub stratum: String,
    /// The realization (independent BCCA cell), when the data carry one.
    pub realization: Option<u64>,
}

/// The selected, usable points of a data file, which pebble each came from, and what was skipped.
#[derive(Debug, Clone, PartialEq)]
pub struct Selected {
    /// Points for the fits.
    pub points: Vec<FitPoint>,
    /// `pebbles[i]` is the pebble of `points[i]`.
    pub pebbles: Vec<PebbleKey>,
    /// Rows skipped per reason (selected rows only).
    pub skipped: SkipCounts,
    /// One line per skipped row (row, key, value, allowed range).
    pub notes: Vec<String>,
}

/// Applies `selection`, skips rows the fits cannot use (counted per [`SkipReason`], a note each),
/// resolves each material once and returns the fit points with their pebbles. `extras` holds the
/// optional columns ([`read_row_extras`]; empty = none).
///
/// Errors: an unknown material, or a row whose `r0_cm` disagrees with its material's r0 (one
/// source of truth for constants).
pub fn select_points(
    path: &Path,
    rows: &[DataRow],
    extras: &[RowExtras],
    selection: &Selection,
) -> Result<Selected, ModelError> {
    let mut materials: HashMap<&str, Material> = HashMap::new();
    let mut out = Selected {
        points: Vec::new(),
        pebbles: Vec::new(),
        skipped: SkipCounts::new(),
        notes: Vec::new(),
    };
    for (i, r) in rows.iter().enumerate() {
        if !selection.accepts(r) {
            continue;
        }
        let extra = extras.get(i).copied().unwrap_or_default();
        let problem = if extra.valid == Some(false) {
            Some((
                SkipReason::FlaggedInvalid,
                format!("row {}: valid = false", i + 1),
            ))
        } else {
            check_row(i + 1, r)
        };
        if let Some((reason, note)) = problem {
            *out.skipped.entry(reason).or_insert(0) += 1;
            out.notes.push(note);
            continue;
        }
        let material = match materials.get(r.material.as_str()) {
            Some(m) => m.clone(),
            None => {
                let m = Material::from_name_or_file(&r.material)?;
                materials.insert(&r.material, m.clone());
                m
            }
        };
        if ((r.r0_cm - material.r0_cm) / material.r0_cm).abs() > 1e-6 {
            return Err(data_err(
                path,
                format!(
                    "row {}: r0_cm = {} differs from material '{}' r0_cm = {}",
                    i + 1,
                    r.r0_cm,
                    r.material,
                    material.r0_cm
                ),
            ));
        }
        out.points.push(FitPoint {
            material,
            phi_s: r.phi_s,
            v0_cm_s: r.v0_cm_s,
            a_over_rp: r.a_over_rp,
            n_con_norm: r.n_con / (r.r_p_cm / r.r0_cm).powi(2),
        });
        out.pebbles.push(PebbleKey {
            stratum: format!("{} phi_s={} n_p={}", r.material, r.phi_s, r.n_p),
            realization: extra.realization,
        });
    }
    Ok(out)
}

/// The selected, usable fit points of `rows` (see [`select_points`]; skipped rows are dropped).
pub fn fit_points(
    path: &Path,
    rows: &[DataRow],
    selection: &Selection,
) -> Result<Vec<FitPoint>, ModelError> {
    Ok(select_points(path, rows, &[], selection)?.points)
}

/// Reads `path` and returns the selected fit points (see [`read_rows`], [`fit_points`]).
pub fn load_fit_points(path: &Path, selection: &Selection) -> Result<Vec<FitPoint>, ModelError> {
    let rows = read_rows(path)?;
    fit_points(path, &rows, selection)
}

/// Writes rows as CSV with the schema's header (used for synthetic data and tests).
pub fn write_rows_csv(path: &Path, rows: &[DataRow]) -> Result<(), ModelError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|e| ModelError::Output {
            path: path.display().to_string(),
            detail: e.to_string(),
        })?;
    }
    let bytes = w.into_inner().map_err(|e| ModelError::Output {
        path: path.display().to_string(),
        detail: e.to_string(),
    })?;
    jkr_contact::io::write_atomically(path, &bytes).map_err(Into::into)
}

/// How to build a synthetic data set from the model itself (tests, demos, benchmarks).
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticSpec {
    /// Material spec written to each row (`ice`, `silicate` or a file).
    pub material: String,
    /// Initial filling factors.
    pub phi_s: Vec<f64>,
    /// True collision velocities (cm/s).
    pub v0_cm_s: Vec<f64>,
    /// Compression constant of model 1 that generates a/r_p.
    pub c: f64,
    /// C_con that generates n_con.
    pub c_con: f64,
    /// Gaussian scatter (standard deviation, in dex) applied to v0 and to n_con.
    pub noise_dex: f64,
    /// Seed of the Pcg64 stream.
    pub seed: u64,
    /// Pebble radius over monomer radius.
    pub r_p_over_r0: f64,
}

/// Rows generated by model 1 (a/r_p from the true v0, then v0 and n_con scattered by
/// `noise_dex` in log10). Saturated (v0 beyond the model's reach) combinations are left out.
pub fn synthetic_rows(spec: &SyntheticSpec) -> Result<Vec<DataRow>, ModelError> {
    use rand::RngExt;
    let material = Material::from_name_or_file(&spec.material)?;
    crate::error::check_positive("r_p_over_r0", spec.r_p_over_r0)?;
    if !(spec.noise_dex.is_finite() && spec.noise_dex >= 0.0) {
        return Err(ModelError::OutOfRange {
            name: "noise_dex",
            value: spec.noise_dex,
            allowed: "finite and >= 0".into(),
        });
    }
    let mut rng = rand_pcg::Pcg64::new(spec.seed as u128, 0xda7a);
    // Box-Muller: one standard normal from two uniforms on (0, 1].
    let mut normal = move || {
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    };
    let r0 = material.r0_cm;
    let r_p = spec.r_p_over_r0 * r0;
    let n_p = |phi: f64| (phi * spec.r_p_over_r0.powi(3)).round() as u64;
    let mut rows = Vec::new();
    for &phi in &spec.phi_s {
        let model = crate::model::ContactModel::new(&material, phi)?
            .with_c(spec.c)?
            .with_c_con(spec.c_con)?;
        for &v0 in &spec.v0_cm_s {
            let sol = model.contact(v0)?;
            if sol.saturated {
                continue;
            }
            let v_noisy = v0 * 10f64.powf(spec.noise_dex * normal());
            let n_con =
                sol.n_con_norm * spec.r_p_over_r0.powi(2) * 10f64.powf(spec.noise_dex * normal());
            rows.push(DataRow {
                material: spec.material.clone(),
                phi_s: phi,
                n_p: n_p(phi),
                v0_cm_s: v_noisy,
                a_over_rp: sol.a_over_rp,
                n_con,
                r_p_cm: r_p,
                r0_cm: r0,
            });
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(v0: f64) -> DataRow {
        DataRow {
            material: "ice".into(),
            phi_s: 0.1,
            n_p: 8555,
            v0_cm_s: v0,
            a_over_rp: 0.3,
            n_con: 100.0,
            r_p_cm: 4.4e-4,
            r0_cm: 1e-5,
        }
    }

    /// Expected: rows read back bit-identical (CSV via ryu shortest round trip, JSON with
    /// float_roundtrip); n_con_norm = 100/44^2 exactly to 1e-15 (r_p/r0 = 44).
    #[test]
    fn csv_and_json_round_trip_and_selection() {
        let dir = tempfile::tempdir().unwrap();
        let rows = vec![row(60.0), row(600.0)];
        let p = dir.path().join("d.csv");
        write_rows_csv(&p, &rows).unwrap();
        assert_eq!(read_rows(&p).unwrap(), rows);
        // Extra columns (the sweep writes n_con_norm, pebble_kind, id) are ignored.
        let px = dir.path().join("x.csv");
        std::fs::write(
            &px,
            "material,phi_s,n_p,v0_cm_s,a_over_rp,n_con,r_p_cm,r0_cm,n_con_norm,pebble_kind,id\n\
             ice,0.1,8555,60,0.3,100,4.4e-4,1e-5,0.05,fid,p1\n",
        )
        .unwrap();
        assert_eq!(read_rows(&px).unwrap()[0].v0_cm_s, 60.0);
        let pj = dir.path().join("d.json");
        std::fs::write(&pj, serde_json::to_string(&rows).unwrap()).unwrap();
        assert_eq!(read_rows(&pj).unwrap(), rows);
        let sel = Selection {
            v0_min_cm_s: Some(200.0),
            ..Default::default()
        };
        let pts = load_fit_points(&p, &sel).unwrap();
        assert_eq!(pts.len(), 1);
        // n_con (r_p/r0)^-2 = 100 / 44^2.
        assert!((pts[0].n_con_norm - 100.0 / 1936.0).abs() < 1e-15);
    }

    /// Expected: issue 5 'Bad input': empty or malformed files and out-of-range values are errors
    /// naming the row/line, the key and the allowed range (substring checks).
    #[test]
    fn bad_files_name_the_problem() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("empty.csv");
        std::fs::write(
            &p,
            "material,phi_s,n_p,v0_cm_s,a_over_rp,n_con,r_p_cm,r0_cm\n",
        )
        .unwrap();
        assert!(read_rows(&p)
            .unwrap_err()
            .to_string()
            .contains("no data rows"));
        std::fs::write(&p, "material,phi_s\nice,abc\n").unwrap();
        assert!(read_rows(&p).unwrap_err().to_string().contains("line 2"));
    }

    /// Expected: issue 18 §1: rows the model cannot describe are skipped, not fatal: each is
    /// counted under its reason and named in a note (row, key, value, allowed range); `valid =
    /// false` and the `realization` column are read from CSV and JSON alike.
    #[test]
    fn bad_rows_are_skipped_with_reasons() {
        let dir = tempfile::tempdir().unwrap();
        let mut rows = vec![row(10.0), row(20.0), row(30.0), row(40.0), row(50.0)];
        rows[1].a_over_rp = 1.5;
        rows[2].v0_cm_s = f64::NAN;
        rows[3].phi_s = 0.8;
        let p = dir.path().join("d.csv");
        write_rows_csv(&p, &rows).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        lines[0].push_str(",valid,realization");
        for (i, l) in lines.iter_mut().enumerate().skip(1) {
            l.push_str(if i == 5 { ",false,1" } else { ",true,0" });
        }
        std::fs::write(&p, lines.join("\n")).unwrap();
        let extras = read_row_extras(&p).unwrap();
        assert_eq!(extras[4].valid, Some(false));
        assert_eq!(extras[4].realization, Some(1));
        let sel =
            select_points(&p, &read_rows(&p).unwrap(), &extras, &Selection::default()).unwrap();
        assert_eq!(sel.points.len(), 1);
        let want: SkipCounts = [
            (SkipReason::AOverRpAtLeast1, 1),
            (SkipReason::NonFinite, 1),
            (SkipReason::OutOfRange, 1),
            (SkipReason::FlaggedInvalid, 1),
        ]
        .into_iter()
        .collect();
        assert_eq!(sel.skipped, want);
        assert!(
            sel.notes.iter().any(|n| n.contains("row 2")
                && n.contains("a_over_rp = 1.5")
                && n.contains("(0, 1)")),
            "{:?}",
            sel.notes
        );
        let pj = dir.path().join("d.json");
        std::fs::write(&pj, r#"[{"valid": false, "realization": 3}, {}]"#).unwrap();
        let ex = read_row_extras(&pj).unwrap();
        assert_eq!(
            ex[0],
            RowExtras {
                valid: Some(false),
                realization: Some(3)
            }
        );
        assert_eq!(ex[1], RowExtras::default());
        std::fs::write(&pj, r#"[{"realization": -1}]"#).unwrap();
        let e = read_row_extras(&pj).unwrap_err().to_string();
        assert!(e.contains("realization = -1") && e.contains(">= 0"), "{e}");
    }
}
