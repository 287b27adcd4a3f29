//! LAMMPS data files, `atom_style sphere`, `units si` (as written by
//! `cargo xtask bench vs-lammps`), so that the same aggregate runs in LAMMPS and in
//! our engine. SI in the file, CGS inside: lengths x100, densities x1e-3, velocities x100.
//!
//! Contact history is not representable in a data file: on import every pair closer than
//! 2 r0 (1 + tolerance) becomes a fresh contact, which is also what LAMMPS does (it sees a
//! contact wherever the spheres overlap).

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;
use jkr_contact::io::write_atomically;
use jkr_contact::Material;
use serde_json::json;

use crate::error::{AggregateError, Result};
use crate::format::Aggregate;
use crate::io::read_file;
use crate::neighbors::touching_contacts;
use crate::order::{renumber, MonomerOrder};

const M_TO_CM: f64 = 100.0;
const KG_M3_TO_G_CM3: f64 = 1e-3;

/// Relative tolerance on the diameter and density of every atom against the material.
const MATCH_TOLERANCE: f64 = 1e-6;

/// Options of the text importers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImportOptions {
    /// Pairs with centre distance up to `2 r0 (1 + contact_tolerance)` become contacts.
    /// 0 reproduces the engine's own rule (delta >= 0); up to ~delta_c / (2 r0) (4e-3 for ice)
    /// is still inside the JKR hysteresis range and accepts inputs of limited precision.
    pub contact_tolerance: f64,
    /// Numbering of the imported monomers (default: reverse Cuthill-McKee order of the
    /// contacts, for cache locality in the engine; the file's ids are kept in the provenance).
    pub order: MonomerOrder,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            contact_tolerance: 0.0,
            order: MonomerOrder::Rcm,
        }
    }
}

impl ImportOptions {
    pub(crate) fn validate(&self) -> Result<()> {
        if !(self.contact_tolerance.is_finite() && (0.0..0.5).contains(&self.contact_tolerance)) {
            return Err(AggregateError::bad_parameter(
                "contact_tolerance",
                self.contact_tolerance,
                "[0, 0.5)",
            ));
        }
        Ok(())
    }
}

/// Reads a LAMMPS data file (atom_style sphere, units si) as an open aggregate of `material`.
///
/// Every atom must have diameter 2 r0 and density rho0 of the material (relative 1e-6), so a
/// wrong `--material` is caught. Image flags, when present, unwrap the positions.
pub fn read_lammps_data(
    path: &Path,
    material: &Material,
    options: &ImportOptions,
) -> Result<Aggregate> {
    material.validate()?;
    options.validate()?;
    let bytes = read_file(path)?;
    let text = String::from_utf8(bytes).map_err(|_| parse_err(path, 0, "not UTF-8 text"))?;
    let data = parse(path, &text)?;

    let r0 = material.r0_cm;
    let rho = material.density_g_cm3;
    let mut ids: Vec<i64> = data.atoms.keys().copied().collect();
    ids.sort_unstable();
    let mut positions = Vec::with_capacity(ids.len());
    let mut velocities = Vec::with_capacity(ids.len());
    let mut spins = Vec::with_capacity(ids.len());
    for id in &ids {
        let a = &data.atoms[id];
        let d_cm = a.diameter_m * M_TO_CM;
        if ((d_cm - 2.0 * r0) / (2.0 * r0)).abs() > MATCH_TOLERANCE {
            return Err(parse_err(
                path,
                a.line,
                &format!(
                    "atom {id} has diameter {} m but material '{}' has 2 r0 = {} m (use --material)",
                    a.diameter_m,
                    material.name,
                    2.0 * r0 / M_TO_CM
                ),
            ));
        }
        let rho_cgs = a.density_kg_m3 * KG_M3_TO_G_CM3;
        if ((rho_cgs - rho) / rho).abs() > MATCH_TOLERANCE {
            return Err(parse_err(
                path,
                a.line,
                &format!(
                    "atom {id} has density {} kg/m^3 but material '{}' has {} kg/m^3 (use --material)",
                    a.density_kg_m3,
                    material.name,
                    rho / KG_M3_TO_G_CM3
                ),
            ));
        }
        let unwrap = DVec3::new(
            a.image[0] as f64 * data.box_len_m.x,
            a.image[1] as f64 * data.box_len_m.y,
            a.image[2] as f64 * data.box_len_m.z,
        );
        positions.push((a.x_m + unwrap) * M_TO_CM);
        let (v, w) = data
            .velocities
            .get(id)
            .copied()
            .unwrap_or((DVec3::ZERO, DVec3::ZERO));
        velocities.push(v * M_TO_CM);
        spins.push(w);
    }
    let mut p = BTreeMap::new();
    crate::geometry::check_extent(&positions, material).map_err(|e| e.with_path(path))?;
    let mut agg = Aggregate::at_rest(material.clone(), positions);
    agg.state.velocities_cm_s = velocities;
    agg.state.angular_velocities_rad_s = spins;
    agg.state.contacts =
        touching_contacts(&agg.state.positions_cm, None, r0, options.contact_tolerance);
    let mut agg = renumber(options.order, agg, &ids, &mut p);
    p.insert("source".into(), json!(path.display().to_string()));
    p.insert(
        "format".into(),
        json!("lammps data, atom_style sphere, units si"),
    );
    p.insert("contact_tolerance".into(), json!(options.contact_tolerance));
    p.insert("material".into(), json!(material.name));
    agg.push_provenance("import-lammps", p);
    agg.validate().map_err(|e| e.with_path(path))?;
    Ok(agg)
}

/// The LAMMPS data text of `agg` (atom_style sphere, units si, one atom type).
///
/// Open aggregates get a box 10 r0 beyond the extremes (as make_aggregate.py does); a periodic
/// aggregate gets its cell `[lo, lo + L)` with `lo` the cell origin of the stored positions.
pub fn lammps_data_string(agg: &Aggregate) -> String {
    let r0_m = agg.material.r0_cm / M_TO_CM;
    let n = agg.monomers();
    let mut s = String::with_capacity(120 * n + 512);
    let _ = writeln!(
        s,
        "# aggregate-gen: N={n} material={} contacts={} box_side_cm={} ({}); units si, atom_style sphere",
        agg.material.name,
        agg.state.contacts.len(),
        agg.box_side_cm.map_or("none".to_string(), |l| format!("{l:e}")),
        crate::format::code_version()
    );
    s.push('\n');
    let _ = writeln!(s, "{n} atoms");
    s.push_str("1 atom types\n\n");
    let (lo, hi): (DVec3, DVec3) = match agg.box_side_cm {
        Some(l) => {
            let lo = crate::format::cell_origin(&agg.state.positions_cm, l);
            (lo / M_TO_CM, (lo + DVec3::splat(l)) / M_TO_CM)
        }
        None if n > 0 => {
            let (mut mn, mut mx) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for &x in &agg.state.positions_cm {
                mn = mn.min(x);
                mx = mx.max(x);
            }
            (
                mn / M_TO_CM - DVec3::splat(10.0 * r0_m),
                mx / M_TO_CM + DVec3::splat(10.0 * r0_m),
            )
        }
        None => (DVec3::splat(-r0_m), DVec3::splat(r0_m)),
    };
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(s, "{:e} {:e} {ax}lo {ax}hi", lo[k], hi[k]);
    }
    s.push_str("\nAtoms # sphere\n\n");
    let diameter_m = 2.0 * r0_m;
    let density = agg.material.density_g_cm3 / KG_M3_TO_G_CM3;
    for (k, x) in agg.state.positions_cm.iter().enumerate() {
        let x = *x / M_TO_CM;
        let _ = writeln!(
            s,
            "{} 1 {diameter_m:e} {density:e} {:e} {:e} {:e}",
            k + 1,
            x.x,
            x.y,
            x.z
        );
    }
    s.push_str("\nVelocities\n\n");
    for (k, (v, w)) in agg
        .state
        .velocities_cm_s
        .iter()
        .zip(&agg.state.angular_velocities_rad_s)
        .enumerate()
    {
        let v = *v / M_TO_CM;
        let _ = writeln!(
            s,
            "{} {:e} {:e} {:e} {:e} {:e} {:e}",
            k + 1,
            v.x,
            v.y,
            v.z,
            w.x,
            w.y,
            w.z
        );
    }
    s
}

/// Writes the LAMMPS data file atomically.
pub fn write_lammps_data(agg: &Aggregate, path: &Path) -> Result<()> {
    agg.validate()?;
    write_atomically(path, lammps_data_string(agg).as_bytes()).map_err(Into::into)
}

#[derive(Debug, Clone, Copy)]
struct AtomLine {
    line: usize,
    diameter_m: f64,
    density_kg_m3: f64,
    x_m: DVec3,
    image: [i64; 3],
}

#[derive(Debug, Default)]
struct DataFile {
    box_len_m: DVec3,
    atoms: HashMap<i64, AtomLine>,
    velocities: HashMap<i64, (DVec3, DVec3)>,
}

fn parse_err(path: &Path, line: usize, reason: &str) -> AggregateError {
    AggregateError::Parse {
        path: path.to_path_buf(),
        line,
        reason: reason.to_string(),
    }
}

fn parse(path: &Path, text: &str) -> Result<DataFile> {
    // (line number, content without comment), blank lines kept for section boundaries.
    let lines: Vec<(usize, &str, &str)> = text
        .lines()
        .enumerate()
        .skip(1) // the first line is always a title
        .map(|(k, l)| {
            let (body, comment) = l.split_once('#').unwrap_or((l, ""));
            (k + 1, body.trim(), comment.trim())
        })
        .collect();
    let mut out = DataFile::default();
    let mut n_atoms: Option<usize> = None;
    let mut n_types: usize = 1;
    let mut lo = DVec3::ZERO;
    let mut hi = DVec3::ZERO;
    let mut k = 0;
    let num = |s: &str, line: usize| -> Result<f64> {
        s.parse::<f64>()
            .map_err(|_| parse_err(path, line, &format!("'{s}' is not a number")))
    };
    // Header.
    while k < lines.len() {
        let (ln, body, _) = lines[k];
        if body.is_empty() {
            k += 1;
            continue;
        }
        let w: Vec<&str> = body.split_whitespace().collect();
        if w.len() >= 2 && w[1] == "atoms" {
            n_atoms = Some(
                w[0].parse()
                    .map_err(|_| parse_err(path, ln, "bad atom count"))?,
            );
        } else if w.len() >= 3 && w[1] == "atom" && w[2] == "types" {
            n_types = w[0]
                .parse()
                .map_err(|_| parse_err(path, ln, "bad atom type count"))?;
        } else if w.len() == 4 && w[3].ends_with("hi") && w[2].ends_with("lo") {
            let axis = match w[2] {
                "xlo" => 0,
                "ylo" => 1,
                "zlo" => 2,
                _ => return Err(parse_err(path, ln, "unknown box bound")),
            };
            lo[axis] = num(w[0], ln)?;
            hi[axis] = num(w[1], ln)?;
        } else if w.len() >= 2 && ["bonds", "angles", "dihedrals", "impropers"].contains(&w[1]) {
            if w[0] != "0" {
                return Err(parse_err(path, ln, "bonded interactions are not supported"));
            }
        } else if w.len() == 6 && w[3] == "xy" {
            return Err(parse_err(path, ln, "triclinic boxes are not supported"));
        } else if w[0].chars().next().is_some_and(|c| c.is_ascii_alphabetic()) {
            break; // first section keyword
        } else if w.len() >= 2 && w[1].ends_with("types") {
            // bond types etc.: irrelevant
        } else {
            return Err(parse_err(
                path,
                ln,
                &format!("unexpected header line '{body}'"),
            ));
        }
        k += 1;
    }
    let n = n_atoms.ok_or_else(|| parse_err(path, 0, "no 'N atoms' line in the header"))?;
    if n == 0 {
        return Err(parse_err(
            path,
            0,
            "the header declares 0 atoms: allowed at least 1",
        ));
    }
    out.box_len_m = hi - lo;
    // Sections: keyword line, then exactly `count` non-blank lines.
    let mut seen_atoms = false;
    while k < lines.len() {
        let (ln, body, comment) = lines[k];
        k += 1;
        if body.is_empty() {
            continue;
        }
        let (count, kind) = match body {
            "Atoms" => {
                if !(comment.is_empty() || comment == "sphere") {
                    return Err(parse_err(
                        path,
                        ln,
                        &format!("atom style '{comment}' is not supported: need atom_style sphere"),
                    ));
                }
                (n, 0)
            }
            "Velocities" => (n, 1),
            "Masses" => (n_types, 2),
            other => {
                return Err(parse_err(
                    path,
                    ln,
                    &format!("unsupported section '{other}'"),
                ));
            }
        };
        let mut got = 0;
        while got < count {
            let Some(&(ln, body, _)) = lines.get(k) else {
                return Err(parse_err(
                    path,
                    ln,
                    &format!("section '{body}' ends after {got} of {count} lines (truncated?)"),
                ));
            };
            k += 1;
            if body.is_empty() {
                continue;
            }
            got += 1;
            let w: Vec<&str> = body.split_whitespace().collect();
            match kind {
                0 => {
                    if !(w.len() == 7 || w.len() == 10) {
                        return Err(parse_err(
                            path,
                            ln,
                            "atom_style sphere line needs 'id type diameter density x y z [ix iy iz]'",
                        ));
                    }
                    let id: i64 = w[0]
                        .parse()
                        .map_err(|_| parse_err(path, ln, "bad atom id"))?;
                    let mut image = [0i64; 3];
                    if w.len() == 10 {
                        for a in 0..3 {
                            image[a] = w[7 + a]
                                .parse()
                                .map_err(|_| parse_err(path, ln, "bad image flag"))?;
                        }
                    }
                    let atom = AtomLine {
                        line: ln,
                        diameter_m: num(w[2], ln)?,
                        density_kg_m3: num(w[3], ln)?,
                        x_m: DVec3::new(num(w[4], ln)?, num(w[5], ln)?, num(w[6], ln)?),
                        image,
                    };
                    if !atom.x_m.is_finite() {
                        return Err(parse_err(path, ln, "non-finite position"));
                    }
                    if out.atoms.insert(id, atom).is_some() {
                        return Err(parse_err(path, ln, &format!("atom id {id} appears twice")));
                    }
                }
                1 => {
                    if w.len() != 7 {
                        return Err(parse_err(
                            path,
                            ln,
                            "velocity line needs 'id vx vy vz wx wy wz'",
                        ));
                    }
                    let id: i64 = w[0]
                        .parse()
                        .map_err(|_| parse_err(path, ln, "bad atom id"))?;
                    let v = DVec3::new(num(w[1], ln)?, num(w[2], ln)?, num(w[3], ln)?);
                    let s = DVec3::new(num(w[4], ln)?, num(w[5], ln)?, num(w[6], ln)?);
                    out.velocities.insert(id, (v, s));
                }
                _ => {}
            }
        }
        seen_atoms |= kind == 0;
    }
    if !seen_atoms {
        return Err(parse_err(path, 0, "no Atoms section"));
    }
    if let Some(id) = out.velocities.keys().find(|id| !out.atoms.contains_key(id)) {
        return Err(parse_err(
            path,
            0,
            &format!("velocity given for unknown atom {id}"),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bcca::bcca;

    /// A 128-monomer BCCA with one moving and one spinning monomer, written as a LAMMPS data
    /// file in a fresh temporary directory (kept alive by the returned guard).
    fn exported_bcca() -> (Material, Aggregate, tempfile::TempDir, std::path::PathBuf) {
        let m = Material::ice();
        let mut agg = bcca(128, 9, &m).unwrap();
        agg.state.velocities_cm_s[3] = DVec3::new(1.0, -2.0, 3.5);
        agg.state.angular_velocities_rad_s[5] = DVec3::new(1e6, 0.0, -2e6);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("data.agg");
        write_lammps_data(&agg, &p).unwrap();
        (m, agg, dir, p)
    }

    #[test]
    fn export_import_keeps_positions_and_contacts() {
        let (m, agg, _dir, p) = exported_bcca();
        // Bonds sit at exactly 2 r0, and the m <-> cm conversion may move them by an ulp:
        // accept contacts within 1e-9 relative.
        let back = read_lammps_data(
            &p,
            &m,
            &ImportOptions {
                contact_tolerance: 1e-9,
                order: MonomerOrder::File,
            },
        )
        .unwrap();
        assert_eq!(back.monomers(), 128);
        for (a, b) in agg.state.positions_cm.iter().zip(&back.state.positions_cm) {
            assert!((*a - *b).length() < 1e-15 * m.r0_cm * 1e3);
        }
        assert!((back.state.velocities_cm_s[3] - agg.state.velocities_cm_s[3]).length() < 1e-12);
        assert_eq!(
            back.state.angular_velocities_rad_s[5],
            agg.state.angular_velocities_rad_s[5]
        );
        let pairs = |a: &Aggregate| {
            a.state
                .contacts
                .iter()
                .map(|c| (c.i, c.j))
                .collect::<Vec<_>>()
        };
        assert_eq!(pairs(&back), pairs(&agg));
    }

    /// The RCM (default) and Morton numberings are permutations of the file's: monomer k is
    /// file atom `file_ids[k]` (provenance) with that atom's position, velocity and spin, and
    /// the contacts are the file order's contacts under the same map.
    #[test]
    fn reordered_imports_renumber_the_file_order() {
        assert_eq!(ImportOptions::default().order, MonomerOrder::Rcm);
        for order in [MonomerOrder::Rcm, MonomerOrder::Morton] {
            renumbered_import_matches_file_order(order);
        }
    }

    fn renumbered_import_matches_file_order(order: MonomerOrder) {
        let (m, _agg, _dir, p) = exported_bcca();
        let opts = |order| ImportOptions {
            contact_tolerance: 1e-9,
            order,
        };
        let file = read_lammps_data(&p, &m, &opts(MonomerOrder::File)).unwrap();
        let sorted = read_lammps_data(&p, &m, &opts(order)).unwrap();
        let prov = &sorted.provenance.last().unwrap().parameters;
        assert_eq!(prov["monomer_order"], order.name());
        // write_lammps_data numbers atoms 1..=n in the aggregate's order.
        let to_file: Vec<usize> = prov["file_ids"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_i64().unwrap() as usize - 1)
            .collect();
        let mut seen = to_file.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..128).collect::<Vec<_>>());
        assert!(to_file.iter().enumerate().any(|(k, &f)| k != f));
        for (k, &f) in to_file.iter().enumerate() {
            assert_eq!(sorted.state.positions_cm[k], file.state.positions_cm[f]);
            assert_eq!(
                sorted.state.velocities_cm_s[k],
                file.state.velocities_cm_s[f]
            );
            assert_eq!(
                sorted.state.angular_velocities_rad_s[k],
                file.state.angular_velocities_rad_s[f]
            );
        }
        let norm = |a: usize, b: usize| (a.min(b), a.max(b));
        let mut mapped: Vec<_> = sorted
            .state
            .contacts
            .iter()
            .map(|c| norm(to_file[c.i], to_file[c.j]))
            .collect();
        mapped.sort_unstable();
        let mut want: Vec<_> = file.state.contacts.iter().map(|c| norm(c.i, c.j)).collect();
        want.sort_unstable();
        assert_eq!(mapped, want);
    }

    #[test]
    fn wrong_material_and_garbage_are_named() {
        let agg = bcca(8, 1, &Material::ice()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("d");
        write_lammps_data(&agg, &p).unwrap();
        let e = read_lammps_data(&p, &Material::silicate(), &ImportOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("density") && e.contains("--material"), "{e}");
        let text = std::fs::read_to_string(&p).unwrap();
        let cut = &text[..text.find("Velocities").unwrap() - 40];
        std::fs::write(&p, cut).unwrap();
        let e = read_lammps_data(&p, &Material::ice(), &ImportOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("truncated") || e.contains("atom_style sphere"),
            "{e}"
        );
    }
}
