//! XYZ import: line 1 the monomer count, line 2 a comment, then `element x y z` per monomer.
//! Lengths in a unit chosen by the caller (XYZ files carry none).

use std::collections::BTreeMap;
use std::path::Path;
use std::str::FromStr;

use glam::DVec3;
use jkr_contact::Material;
use serde_json::json;

use crate::error::{AggregateError, Result};
use crate::format::Aggregate;
use crate::io::read_file;
use crate::lammps::ImportOptions;
use crate::neighbors::touching_contacts;
use crate::order::renumber;

/// Length unit of XYZ coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LengthUnit {
    /// Centimetres.
    Cm,
    /// Metres.
    M,
    /// Micrometres.
    Um,
    /// Nanometres.
    Nm,
    /// Angstrom.
    Angstrom,
    /// Multiples of the monomer radius r0 (common in aggregate generators).
    R0,
}

impl LengthUnit {
    /// Centimetres per unit (r0 = the material's monomer radius).
    pub fn cm_per_unit(self, r0_cm: f64) -> f64 {
        match self {
            Self::Cm => 1.0,
            Self::M => 100.0,
            Self::Um => 1e-4,
            Self::Nm => 1e-7,
            Self::Angstrom => 1e-8,
            Self::R0 => r0_cm,
        }
    }
}

impl FromStr for LengthUnit {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Ok(match s {
            "cm" => Self::Cm,
            "m" => Self::M,
            "um" => Self::Um,
            "nm" => Self::Nm,
            "angstrom" | "A" => Self::Angstrom,
            "r0" => Self::R0,
            other => {
                return Err(format!(
                    "unknown length unit '{other}': use cm, m, um, nm, angstrom or r0"
                ))
            }
        })
    }
}

/// Reads an XYZ file as an open aggregate at rest of `material`; touching pairs become contacts.
pub fn read_xyz(
    path: &Path,
    material: &Material,
    unit: LengthUnit,
    options: &ImportOptions,
) -> Result<Aggregate> {
    material.validate()?;
    options.validate()?;
    let err = |line: usize, reason: String| AggregateError::Parse {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let bytes = read_file(path)?;
    let text = String::from_utf8(bytes).map_err(|_| err(0, "not UTF-8 text".into()))?;
    let mut lines = text.lines().enumerate();
    let n: usize = lines
        .next()
        .and_then(|(_, l)| l.trim().parse().ok())
        .ok_or_else(|| err(1, "first line must be the number of monomers".into()))?;
    if n == 0 {
        return Err(err(1, "declares 0 monomers: allowed at least 1".into()));
    }
    lines.next(); // comment
    let scale = unit.cm_per_unit(material.r0_cm);
    let mut positions = Vec::with_capacity(n);
    for (k, l) in lines {
        if l.trim().is_empty() {
            continue;
        }
        if positions.len() == n {
            return Err(err(k + 1, format!("more than the {n} monomers announced")));
        }
        let w: Vec<&str> = l.split_whitespace().collect();
        if w.len() < 4 {
            return Err(err(k + 1, "expected 'element x y z'".into()));
        }
        let mut x = [0.0; 3];
        for a in 0..3 {
            x[a] = w[1 + a]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(k + 1, format!("'{}' is not a finite number", w[1 + a])))?;
        }
        positions.push(DVec3::from_array(x) * scale);
    }
    if positions.len() != n {
        return Err(err(
            0,
            format!(
                "{} monomers found, {n} announced (truncated?)",
                positions.len()
            ),
        ));
    }
    let mut p = BTreeMap::new();
    // XYZ has no ids: a monomer's file id is its 1-based position in the file.
    let n = positions.len();
    let ids: Vec<i64> = (1..=n as i64).collect();
    crate::geometry::check_extent(&positions, material).map_err(|e| e.with_path(path))?;
    let mut agg = Aggregate::at_rest(material.clone(), positions);
    agg.state.contacts = touching_contacts(
        &agg.state.positions_cm,
        None,
        material.r0_cm,
        options.contact_tolerance,
    );
    let mut agg = renumber(options.order, agg, &ids, &mut p);
    p.insert("source".into(), json!(path.display().to_string()));
    p.insert("unit_cm".into(), json!(scale));
    p.insert("contact_tolerance".into(), json!(options.contact_tolerance));
    p.insert("material".into(), json!(material.name));
    agg.push_provenance("import-xyz", p);
    agg.validate().map_err(|e| e.with_path(path))?;
    Ok(agg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_dimer_in_r0_units() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.xyz");
        std::fs::write(&p, "3\ncomment\nSi 0 0 0\nSi 2 0 0\nSi 0 0 5\n").unwrap();
        let agg = read_xyz(
            &p,
            &Material::ice(),
            LengthUnit::R0,
            &ImportOptions::default(),
        )
        .unwrap();
        assert_eq!(agg.monomers(), 3);
        assert_eq!(agg.state.contacts.len(), 1);
        assert_eq!(agg.state.positions_cm[1].x, 2e-5);
        std::fs::write(&p, "4\ncomment\nSi 0 0 0\n").unwrap();
        let e = read_xyz(
            &p,
            &Material::ice(),
            LengthUnit::R0,
            &ImportOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("truncated"), "{e}");
    }
}
