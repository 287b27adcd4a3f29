//! The aggregate file format (`docs/formats.md`): one versioned JSON document per aggregate,
//! with exact f64 round trip (serde_json's `float_roundtrip` feature: without it some f64
//! values come back one ulp off) and atomic writes (temp file + rename).

use std::collections::{BTreeMap, HashSet};
use std::path::Path;

use glam::DVec3;
use jkr_contact::io::write_atomically;
use jkr_contact::Material;
use serde::{Deserialize, Serialize};

use crate::error::{AggregateError, Result};
use crate::io::read_file;

/// The format version this build reads and writes. Bump it on any change of meaning or shape.
pub const FORMAT_VERSION: u32 = 1;

pub use jkr_contact::engine::{ContactRecord, State};

/// One aggregate of identical monomers: the full dynamical state the engine needs to continue
/// a run exactly, plus where it came from. CGS units, unit in every field name.
#[derive(Debug, Clone, PartialEq)]
pub struct Aggregate {
    /// Always [`FORMAT_VERSION`] in memory; checked on read.
    pub format_version: u32,
    /// The monomer material (all monomers are identical, radius `material.r0_cm`).
    pub material: Material,
    /// Positions (cm; in a periodic box in the engine's primary cell), velocities (cm/s),
    /// angular velocities (rad/s) and every contact with its full history.
    pub state: State,
    /// Side of the cubic periodic box (cm); `None` for an open (non-periodic) aggregate.
    pub box_side_cm: Option<f64>,
    /// The RNG seed of the step that made the structure (BCCA), if any.
    pub seed: Option<u64>,
    /// Every step that produced this aggregate, oldest first.
    pub provenance: Vec<Provenance>,
    /// BCCA growth history (one entry per cluster size), kept for the fractal dimension.
    /// Dropped by steps that destroy the fractal structure (compression, carving).
    pub bcca_growth: Option<Vec<GrowthLevel>>,
}

/// The file layout of an [`Aggregate`] (docs/formats.md), borrowed for writing: the state's
/// arrays are top-level keys, in this order.
#[derive(Serialize)]
#[serde(rename = "Aggregate")]
struct AggregateFileRef<'a> {
    format_version: u32,
    material: &'a Material,
    positions_cm: &'a [DVec3],
    velocities_cm_s: &'a [DVec3],
    angular_velocities_rad_s: &'a [DVec3],
    contacts: &'a [ContactRecord],
    box_side_cm: Option<f64>,
    seed: Option<u64>,
    provenance: &'a [Provenance],
    bcca_growth: &'a Option<Vec<GrowthLevel>>,
}

/// The same layout, owned, for reading; unknown keys are refused.
#[derive(Deserialize)]
#[serde(rename = "Aggregate", deny_unknown_fields)]
struct AggregateFile {
    format_version: u32,
    material: Material,
    positions_cm: Vec<DVec3>,
    velocities_cm_s: Vec<DVec3>,
    angular_velocities_rad_s: Vec<DVec3>,
    contacts: Vec<ContactRecord>,
    box_side_cm: Option<f64>,
    seed: Option<u64>,
    provenance: Vec<Provenance>,
    bcca_growth: Option<Vec<GrowthLevel>>,
}

impl Serialize for Aggregate {
    fn serialize<S: serde::Serializer>(
        &self,
        serializer: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        AggregateFileRef {
            format_version: self.format_version,
            material: &self.material,
            positions_cm: &self.state.positions_cm,
            velocities_cm_s: &self.state.velocities_cm_s,
            angular_velocities_rad_s: &self.state.angular_velocities_rad_s,
            contacts: &self.state.contacts,
            box_side_cm: self.box_side_cm,
            seed: self.seed,
            provenance: &self.provenance,
            bcca_growth: &self.bcca_growth,
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for Aggregate {
    fn deserialize<D: serde::Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error> {
        let f = AggregateFile::deserialize(deserializer)?;
        Ok(Self {
            format_version: f.format_version,
            material: f.material,
            state: State {
                positions_cm: f.positions_cm,
                velocities_cm_s: f.velocities_cm_s,
                angular_velocities_rad_s: f.angular_velocities_rad_s,
                contacts: f.contacts,
            },
            box_side_cm: f.box_side_cm,
            seed: f.seed,
            provenance: f.provenance,
            bcca_growth: f.bcca_growth,
        })
    }
}

/// One processing step: which code, which operation, with which parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// `aggregate-gen <crate version> (git <rev>)`.
    pub code_version: String,
    /// The operation (`bcca`, `compress`, `carve`, `import-lammps`, ...).
    pub command: String,
    /// Every parameter of the operation (sorted by name, so the output is deterministic).
    pub parameters: BTreeMap<String, serde_json::Value>,
}

impl Provenance {
    /// A step of this build with the given operation and parameters.
    pub fn new(command: &str, parameters: BTreeMap<String, serde_json::Value>) -> Self {
        Self {
            code_version: code_version(),
            command: command.to_string(),
            parameters,
        }
    }
}

/// This build's version string, recorded in every provenance entry.
pub fn code_version() -> String {
    format!(
        "aggregate-gen {} (git {})",
        env!("CARGO_PKG_VERSION"),
        jkr_contact::GIT_REVISION
    )
}

/// Statistics of all clusters of one size during BCCA growth (docs/physics.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrowthLevel {
    /// Monomers per cluster, n = 2^level.
    pub monomers_per_cluster: u64,
    /// Number of clusters of that size.
    pub clusters: u64,
    /// Mean radius of gyration a_g of those clusters (cm, monomer centres).
    pub radius_of_gyration_mean_cm: f64,
    /// Standard deviation of a_g between the clusters (cm; 0 for a single cluster).
    pub radius_of_gyration_std_cm: f64,
}

/// Reads only the version, so that a newer file is reported as such rather than as garbage.
#[derive(Deserialize)]
struct VersionProbe {
    format_version: Option<serde_json::Value>,
}

impl Aggregate {
    /// A fresh aggregate at rest with no contacts, no box and no history.
    pub fn at_rest(material: Material, positions_cm: Vec<DVec3>) -> Self {
        Self::from_state(material, State::at_rest(positions_cm), None)
    }

    /// An aggregate of `material` holding `state`, in a periodic box of side `box_side_cm`
    /// (`None`: open space), with no seed and no history.
    pub fn from_state(material: Material, state: State, box_side_cm: Option<f64>) -> Self {
        Self {
            format_version: FORMAT_VERSION,
            material,
            state,
            box_side_cm,
            seed: None,
            provenance: Vec::new(),
            bcca_growth: None,
        }
    }

    /// Number of monomers.
    pub fn monomers(&self) -> usize {
        self.state.positions_cm.len()
    }

    /// Serialises to the canonical bytes of the format (compact JSON and a final newline).
    pub fn to_json_bytes(&self) -> Result<Vec<u8>> {
        self.validate()?;
        let mut bytes = serde_json::to_vec(self).map_err(|e| AggregateError::Invalid {
            path: None,
            reason: format!("cannot serialise: {e}"),
        })?;
        bytes.push(b'\n');
        Ok(bytes)
    }

    /// Parses the canonical bytes, checking the version first and the content after.
    pub fn from_json_slice(bytes: &[u8]) -> Result<Self> {
        let corrupt = |source| AggregateError::Corrupt {
            path: "<memory>".into(),
            source,
        };
        let probe: VersionProbe = serde_json::from_slice(bytes).map_err(corrupt)?;
        match probe.format_version {
            Some(serde_json::Value::Number(n)) if n.as_u64() == Some(FORMAT_VERSION as u64) => {}
            Some(other) => {
                return Err(AggregateError::UnknownVersion {
                    path: "<memory>".into(),
                    found: other.to_string(),
                    supported: FORMAT_VERSION,
                })
            }
            None => {
                return Err(AggregateError::invalid(
                    "no `format_version` key: this is not an aggregate file",
                ))
            }
        }
        let agg: Aggregate = serde_json::from_slice(bytes).map_err(corrupt)?;
        agg.validate()?;
        Ok(agg)
    }

    /// Reads and validates an aggregate file.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = read_file(path)?;
        Self::from_json_slice(&bytes).map_err(|e| e.with_path(path))
    }

    /// Validates, then writes atomically (temp file in the same directory + rename).
    pub fn write(&self, path: &Path) -> Result<()> {
        let bytes = self.to_json_bytes().map_err(|e| e.with_path(path))?;
        write_atomically(path, &bytes).map_err(Into::into)
    }

    /// Checks every structural and physical invariant the rest of the pipeline relies on.
    pub fn validate(&self) -> Result<()> {
        let bad = |reason: String| Err(AggregateError::invalid(reason));
        if self.format_version != FORMAT_VERSION {
            return Err(AggregateError::UnknownVersion {
                path: "<memory>".into(),
                found: self.format_version.to_string(),
                supported: FORMAT_VERSION,
            });
        }
        self.material.validate()?;
        let n = self.state.positions_cm.len();
        if self.state.velocities_cm_s.len() != n || self.state.angular_velocities_rad_s.len() != n {
            return bad(format!(
                "{n} positions but {} velocities and {} angular velocities",
                self.state.velocities_cm_s.len(),
                self.state.angular_velocities_rad_s.len()
            ));
        }
        for (name, v) in [
            ("positions_cm", &self.state.positions_cm),
            ("velocities_cm_s", &self.state.velocities_cm_s),
            (
                "angular_velocities_rad_s",
                &self.state.angular_velocities_rad_s,
            ),
        ] {
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return bad(format!("{name}[{k}] is not finite"));
            }
        }
        crate::geometry::check_extent(&self.state.positions_cm, &self.material)?;
        if let Some(l) = self.box_side_cm {
            let max = 2.0 * crate::geometry::MAX_COORDINATE_OVER_R0 * self.material.r0_cm;
            if !(l.is_finite() && l > 0.0 && l <= max) {
                return bad(format!(
                    "box_side_cm = {l:e}: allowed finite, > 0 and <= {max:e} cm (2e6 r0)"
                ));
            }
        }
        crate::geometry::check_overlaps(
            &self.state.positions_cm,
            self.box_side_cm,
            &self.material,
        )?;
        let mut seen = HashSet::with_capacity(self.state.contacts.len());
        for (k, c) in self.state.contacts.iter().enumerate() {
            if !(c.i < c.j && c.j < n) {
                return bad(format!(
                    "contact {k} joins monomers {} and {}: need i < j < {n}",
                    c.i, c.j
                ));
            }
            if self.box_side_cm.is_none() && c.shift != [0, 0, 0] {
                return bad(format!(
                    "contact {k} has periodic shift {:?} but the aggregate has no box",
                    c.shift
                ));
            }
            let unit = |v: DVec3| v.is_finite() && (v.length() - 1.0).abs() < 1e-6;
            if !(unit(c.n_i) && unit(c.n_j) && c.twist_rad.is_finite()) {
                return bad(format!(
                    "contact {k} ({}-{}) has non-unit pointers or a non-finite twist",
                    c.i, c.j
                ));
            }
            if !seen.insert((c.i, c.j, c.shift)) {
                return bad(format!("contact {k} ({}-{}) is listed twice", c.i, c.j));
            }
        }
        if let Some(levels) = &self.bcca_growth {
            if levels.iter().any(|l| {
                !(l.radius_of_gyration_mean_cm.is_finite()
                    && l.radius_of_gyration_std_cm.is_finite())
            }) {
                return bad("bcca_growth holds a non-finite radius".into());
            }
        }
        Ok(())
    }

    /// Appends a provenance step of this build.
    pub(crate) fn push_provenance(
        &mut self,
        command: &str,
        parameters: BTreeMap<String, serde_json::Value>,
    ) {
        self.provenance.push(Provenance::new(command, parameters));
    }
}

/// Origin of the periodic cell that holds `positions` (each axis): 0 when they all lie in
/// `[0, L)`, `-L/2` when they lie in `[-L/2, L/2)`, otherwise the smallest coordinate.
pub(crate) fn cell_origin(positions: &[DVec3], l: f64) -> DVec3 {
    let mut o = DVec3::ZERO;
    for axis in 0..3 {
        let (mn, mx) = positions
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x[axis]), b.max(x[axis]))
            });
        o[axis] = if mn >= 0.0 && mx < l {
            0.0
        } else if mn >= -0.5 * l && mx < 0.5 * l {
            -0.5 * l
        } else {
            mn
        };
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Aggregate {
        // Awkward floats on purpose: without float_roundtrip about one in five changes. The
        // x offset of 5 r0 per monomer keeps them apart (validate refuses deep overlaps).
        let positions: Vec<DVec3> = (0..50)
            .map(|k| {
                let t = k as f64 * 0.731_234_567_891_234_5;
                let x = k as f64 * 5.0e-5 + t.sin() * 1.1e-5;
                DVec3::new(x, t.cos() * 3.3e-6, (t * 0.1).tan() * 7.0e-6)
            })
            .collect();
        let mut agg = Aggregate::at_rest(Material::ice(), positions);
        for (k, v) in agg.state.velocities_cm_s.iter_mut().enumerate() {
            *v = DVec3::new(0.1 / (k as f64 + 3.0), -1e-3 * k as f64, 1.0 / 3.0);
        }
        let e = DVec3::new(1.0, 2.0, 2.0) / 3.0;
        agg.state.contacts.push(ContactRecord {
            i: 0,
            j: 7,
            shift: [0, 0, 0],
            n_i: e,
            n_j: -e,
            twist_rad: 1.0e-3 / 7.0,
        });
        agg.seed = Some(u64::MAX - 12345);
        let mut p = BTreeMap::new();
        p.insert("x".to_string(), serde_json::json!(0.1 + 0.2));
        agg.push_provenance("test", p);
        agg
    }

    #[test]
    fn write_read_write_gives_identical_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let p1 = dir.path().join("a.json");
        let p2 = dir.path().join("b.json");
        let agg = sample();
        agg.write(&p1).unwrap();
        let back = Aggregate::read(&p1).unwrap();
        assert_eq!(agg, back, "every f64 must survive exactly");
        back.write(&p2).unwrap();
        assert_eq!(std::fs::read(&p1).unwrap(), std::fs::read(&p2).unwrap());
    }

    #[test]
    fn truncated_file_is_reported_as_corrupt() {
        let bytes = sample().to_json_bytes().unwrap();
        for cut in [1, bytes.len() / 3, bytes.len() - 3] {
            let err = Aggregate::from_json_slice(&bytes[..cut]).unwrap_err();
            assert!(matches!(err, AggregateError::Corrupt { .. }), "{err}");
            assert!(err.to_string().contains("truncated or corrupted"), "{err}");
        }
    }

    #[test]
    fn unknown_version_is_named() {
        let text = String::from_utf8(sample().to_json_bytes().unwrap()).unwrap();
        let text = text.replacen("\"format_version\":1", "\"format_version\":7", 1);
        let err = Aggregate::from_json_slice(text.as_bytes()).unwrap_err();
        assert!(
            matches!(err, AggregateError::UnknownVersion { .. }),
            "{err}"
        );
        assert!(err.to_string().contains("version 7"), "{err}");
    }

    #[test]
    fn inconsistent_content_is_rejected() {
        let mut agg = sample();
        agg.state.contacts[0].j = 500;
        assert!(agg
            .to_json_bytes()
            .unwrap_err()
            .to_string()
            .contains("contact 0"));
        let mut agg = sample();
        agg.state.velocities_cm_s.pop();
        assert!(agg.validate().is_err());
        let mut agg = sample();
        agg.state.positions_cm[3].x = f64::NAN;
        assert!(agg
            .validate()
            .unwrap_err()
            .to_string()
            .contains("positions_cm[3]"));
        let err = Aggregate::from_json_slice(b"{\"hello\": 1}").unwrap_err();
        assert!(err.to_string().contains("not an aggregate"), "{err}");
    }

    #[test]
    fn failed_write_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.json");
        let mut agg = sample();
        agg.state.positions_cm[0].y = f64::INFINITY;
        assert!(agg.write(&p).is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
