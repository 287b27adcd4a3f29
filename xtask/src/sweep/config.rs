//! The sweep configuration: the TOML file a preset or a user provides, its validation, and the
//! hash that ties a results folder to the configuration that produced it.
//!
//! Every key carries its unit in its name (`v0_cm_s`, `dt_over_tc`). Keys that are checked for
//! range after parsing are read as `toml::Spanned` so that a bad value is reported with its line,
//! not only its name.

use std::ops::Range;
use std::path::{Path, PathBuf};

use jkr_contact::Material;
use serde::{Deserialize, Serialize};
use toml::Spanned;

/// The committed presets, embedded so that `--preset quick` works from any directory.
pub const PRESETS: &[(&str, &str)] = &[
    ("smoke", include_str!("../../presets/smoke.toml")),
    ("quick", include_str!("../../presets/quick.toml")),
    ("paper", include_str!("../../presets/paper.toml")),
];

/// Closest packing of equal spheres, sqrt(2) pi / 6: a filling factor the model cannot exceed.
pub const PHI_MAX: f64 = 0.740_480_489_693_061;

/// Why a configuration could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// `--preset NAME` that is neither a committed preset nor an existing file.
    #[error("unknown preset '{0}': use smoke, quick, paper or the path of a TOML config file")]
    UnknownPreset(String),
    /// The config file could not be read.
    #[error("cannot read config file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// TOML syntax or schema error (unknown key, wrong type, missing key).
    #[error("{origin}:{line}:{column}: {message}")]
    Parse {
        /// File name or `preset NAME`.
        origin: String,
        /// 1-based line of the offending text.
        line: usize,
        /// 1-based column.
        column: usize,
        /// toml's message, which names the key.
        message: String,
    },
    /// A value of the right type but outside its allowed range.
    #[error("{origin}:{line}: key `{key}` = {value}: {allowed}")]
    Invalid {
        /// File name or `preset NAME`.
        origin: String,
        /// 1-based line of the value.
        line: usize,
        /// Dotted key path.
        key: String,
        /// The value as written.
        value: String,
        /// What would be accepted.
        allowed: String,
    },
}

/// The file as written (spans kept for error messages). See `docs/sweep.md` for every key.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConfig {
    name: String,
    #[serde(default)]
    description: String,
    master_seed: u64,
    pebbles: RawPebbles,
    collision: RawCollision,
    #[serde(rename = "materials")]
    materials: Spanned<Vec<RawMaterialGrid>>,
    #[serde(default)]
    fit: RawFit,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPebbles {
    cell_monomers: Spanned<i64>,
    eight_cell: bool,
    compression_strain_rate: Spanned<f64>,
    #[serde(default = "default_true")]
    chain_compression: bool,
    #[serde(default)]
    dt_over_tc: Option<Spanned<f64>>,
    #[serde(default)]
    relax_max_steps: Option<Spanned<i64>>,
    #[serde(default)]
    relax_kinetic_tolerance: Option<Spanned<f64>>,
    #[serde(default)]
    compression_box_motion: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCollision {
    dt_over_tc: Spanned<f64>,
    #[serde(default = "zero_spanned")]
    k_n: Spanned<f64>,
    orientations: Spanned<i64>,
    max_steps: Spanned<i64>,
    #[serde(default)]
    gap_over_r0: Option<Spanned<f64>>,
    #[serde(default)]
    check_every_tc: Option<Spanned<f64>>,
    #[serde(default)]
    settle_window_tc: Option<Spanned<f64>>,
    #[serde(default)]
    settle_v_rel_frac: Option<Spanned<f64>>,
    #[serde(default)]
    contact_change_tol: Option<Spanned<i64>>,
    #[serde(default)]
    separation_window_tc: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterialGrid {
    material: Spanned<String>,
    phi_s: Spanned<Vec<f64>>,
    v0_cm_s: Spanned<Vec<f64>>,
    #[serde(default)]
    compression_strain_rate: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFit {
    #[serde(default = "default_fit_materials")]
    materials: Vec<String>,
    #[serde(default = "zero_spanned")]
    fiducial_v0_min_cm_s: Spanned<f64>,
    #[serde(default = "default_c_range")]
    c_range: Spanned<Vec<f64>>,
    #[serde(default = "default_c_con_range")]
    c_con_range: Spanned<Vec<f64>>,
    #[serde(default = "default_c2_range")]
    c2_range: Spanned<Vec<f64>>,
}

impl Default for RawFit {
    fn default() -> Self {
        Self {
            materials: default_fit_materials(),
            fiducial_v0_min_cm_s: Spanned::new(0..0, 0.0),
            c_range: default_c_range(),
            c_con_range: default_c_con_range(),
            c2_range: default_c2_range(),
        }
    }
}

fn zero_spanned() -> Spanned<f64> {
    Spanned::new(0..0, 0.0)
}
fn default_true() -> bool {
    true
}
fn default_fit_materials() -> Vec<String> {
    vec!["ice".into()]
}
fn default_c_range() -> Spanned<Vec<f64>> {
    Spanned::new(0..0, vec![0.05, 50.0])
}
fn default_c_con_range() -> Spanned<Vec<f64>> {
    Spanned::new(0..0, vec![0.01, 10.0])
}
fn default_c2_range() -> Spanned<Vec<f64>> {
    Spanned::new(0..0, vec![0.1, 500.0])
}

/// How pebbles are prepared.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PebbleConfig {
    /// Monomers in the BCCA cell (a power of two; the paper uses 16384).
    pub cell_monomers: usize,
    /// Also build eight-cell pebbles (2x2x2 tiling, then carving), as the paper's larger runs.
    pub eight_cell: bool,
    /// Dimensionless compression rate C_v = -(dL/dt) t_c / L.
    pub compression_strain_rate: f64,
    /// Compress to each phi_s in turn from the previous one (one pass to the largest phi_s)
    /// instead of from the BCCA each time.
    pub chain_compression: bool,
    /// Time step of compression and relaxation (fraction of t_c); `None`: aggregate-gen's
    /// default.
    pub dt_over_tc: Option<f64>,
    /// Cap on the steps of each relaxation (after compression, after carving); `None`:
    /// aggregate-gen's default.
    pub relax_max_steps: Option<u64>,
    /// Relaxation ends when E_kin / N < this x E_roll; `None`: aggregate-gen's default.
    pub relax_kinetic_tolerance: Option<f64>,
    /// How the compression box moves the monomers (`affine`, aggregate-gen's default, or
    /// `moving_images`); part of the config hash, so a sweep is never resumed with the other.
    pub compression_box_motion: aggregate_gen::BoxMotion,
}

/// How each collision is run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollisionConfig {
    /// Time step as a fraction of the material's t_c.
    pub dt_over_tc: f64,
    /// Normal damping coefficient during collisions (the paper uses 0).
    pub k_n: f64,
    /// Random relative orientations per (material, phi_s, pebble, v0).
    pub orientations: u32,
    /// Hard cap on steps per collision (the stopping rule usually ends it earlier).
    pub max_steps: u64,
    /// Initial gap between the closest monomers of the two pebbles (r0); `None`: collision-sim's
    /// default. Likewise for the stopping-rule keys below (docs/collisions.md describes them).
    pub gap_over_r0: Option<f64>,
    /// Sampling interval of the stopping rule and the connection series (t_c).
    pub check_every_tc: Option<f64>,
    /// How long "stuck and settled" must hold before stopping (t_c).
    pub settle_window_tc: Option<f64>,
    /// Relative centre-of-mass speed below which the pair counts as settled (fraction of v0).
    pub settle_v_rel_frac: Option<f64>,
    /// 0: the contact set must be unchanged over the window; n > 0: contact count may drift by n.
    pub contact_change_tol: Option<u64>,
    /// How long "separated" must hold before stopping (t_c).
    pub separation_window_tc: Option<f64>,
}

/// One material's part of the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MaterialGrid {
    /// The spec as written (`ice`, `silicate` or a material JSON path).
    pub spec: String,
    /// The resolved material parameters (what the hash covers).
    pub material: Material,
    /// Initial filling factors, ascending.
    pub phi_s: Vec<f64>,
    /// Collision velocities v0 (cm/s), ascending.
    pub v0_cm_s: Vec<f64>,
    /// This material's compression rate C_v, overriding `pebbles.compression_strain_rate`
    /// (weakly sticky silicate needs a slower box than ice).
    pub compression_strain_rate: Option<f64>,
}

impl MaterialGrid {
    /// The pebble settings for this material (its own compression rate, if any).
    pub fn pebble_config(&self, base: &PebbleConfig) -> PebbleConfig {
        let mut p = base.clone();
        if let Some(r) = self.compression_strain_rate {
            p.compression_strain_rate = r;
        }
        p
    }
}

/// Which points enter the fits (analysis only: not part of the config hash).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitConfig {
    /// Material names whose points enter the fits of C, C_con and C_2 (the paper fits ice).
    pub materials: Vec<String>,
    /// Fiducial (one-cell) pebbles enter the fit only at v0 >= this (cm/s); the paper uses 200
    /// because slow collisions of small pebbles have about one contact point. Eight-cell
    /// pebbles always enter.
    pub fiducial_v0_min_cm_s: f64,
    /// Bracket [min, max] for C.
    pub c_range: [f64; 2],
    /// Bracket [min, max] for C_con.
    pub c_con_range: [f64; 2],
    /// Bracket [min, max] for C_2.
    pub c2_range: [f64; 2],
}

/// A validated sweep configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepConfig {
    /// Label used in the report.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Master seed: every random stream derives from it and from the identity of what it seeds.
    pub master_seed: u64,
    /// Pebble preparation.
    pub pebbles: PebbleConfig,
    /// Collisions.
    pub collision: CollisionConfig,
    /// Grid per material.
    pub materials: Vec<MaterialGrid>,
    /// Fitting.
    pub fit: FitConfig,
}

/// Where a config came from, for messages.
#[derive(Debug, Clone)]
pub struct ConfigSource {
    /// `preset quick` or the file path.
    pub origin: String,
    /// The TOML text.
    pub text: String,
    /// Directory that relative material paths are resolved against.
    pub base_dir: PathBuf,
}

impl ConfigSource {
    /// A committed preset by name, or a file path.
    pub fn locate(preset: &str) -> Result<Self, ConfigError> {
        if let Some((name, text)) = PRESETS.iter().find(|(n, _)| *n == preset) {
            return Ok(Self {
                origin: format!("preset {name}"),
                text: (*text).to_string(),
                base_dir: std::env::current_dir().unwrap_or_default(),
            });
        }
        let path = Path::new(preset);
        if !path.is_file() {
            return Err(ConfigError::UnknownPreset(preset.to_string()));
        }
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Ok(Self {
            origin: path.display().to_string(),
            text,
            base_dir: path
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| PathBuf::from(".")),
        })
    }

    /// Parses and validates.
    pub fn parse(&self) -> Result<SweepConfig, ConfigError> {
        let raw: RawConfig = toml::from_str(&self.text).map_err(|e| {
            let (line, column) = e
                .span()
                .map(|s| line_col(&self.text, s.start))
                .unwrap_or((0, 0));
            let message = e.message().trim().to_string();
            // toml names the key only when it has no span; recover it from the text so the
            // message always says which key is wrong.
            let message = match key_at_line(&self.text, line) {
                Some(key) if !message.contains(&key) => format!("key `{key}`: {message}"),
                _ => message,
            };
            ConfigError::Parse {
                origin: self.origin.clone(),
                line,
                column,
                message,
            }
        })?;
        Validator { src: self }.validate(raw)
    }
}

/// The dotted key assigned on 1-based `line` (`collision.max_steps`), from the last table
/// header above it; `None` if that line is not a `key = value` line.
fn key_at_line(text: &str, line: usize) -> Option<String> {
    let mut table = String::new();
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.starts_with('[') {
            table = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
        }
        if i + 1 == line {
            let (k, _) = t.split_once('=')?;
            let k = k.trim();
            if k.is_empty() || k.starts_with('#') {
                return None;
            }
            return Some(if table.is_empty() {
                k.to_string()
            } else {
                format!("{table}.{k}")
            });
        }
    }
    None
}

/// 1-based line and column of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.len(), |p| before.len() - p - 1)
        + 1;
    (line, column)
}

struct Validator<'a> {
    src: &'a ConfigSource,
}

impl Validator<'_> {
    fn err(
        &self,
        span: Range<usize>,
        key: &str,
        value: impl ToString,
        allowed: &str,
    ) -> ConfigError {
        ConfigError::Invalid {
            origin: self.src.origin.clone(),
            line: line_col(&self.src.text, span.start).0,
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }

    fn positive(&self, v: &Spanned<f64>, key: &str) -> Result<f64, ConfigError> {
        let x = *v.get_ref();
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(v.span(), key, x, "must be finite and > 0"))
        }
    }

    fn opt_positive(
        &self,
        v: &Option<Spanned<f64>>,
        key: &str,
    ) -> Result<Option<f64>, ConfigError> {
        v.as_ref().map(|v| self.positive(v, key)).transpose()
    }

    fn count(&self, v: &Spanned<i64>, key: &str, min: i64) -> Result<u64, ConfigError> {
        let x = *v.get_ref();
        if x >= min {
            Ok(x as u64)
        } else {
            Err(self.err(v.span(), key, x, &format!("must be an integer >= {min}")))
        }
    }

    fn range(&self, v: &Spanned<Vec<f64>>, key: &str) -> Result<[f64; 2], ConfigError> {
        match v.get_ref().as_slice() {
            [a, b] if a.is_finite() && b.is_finite() && *a > 0.0 && a < b => Ok([*a, *b]),
            other => Err(self.err(
                v.span(),
                key,
                format!("{other:?}"),
                "must be [min, max] with 0 < min < max",
            )),
        }
    }

    /// A non-empty list of distinct values, each passing `ok`, returned sorted.
    fn list(
        &self,
        v: &Spanned<Vec<f64>>,
        key: &str,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> Result<Vec<f64>, ConfigError> {
        let xs = v.get_ref();
        if xs.is_empty() {
            return Err(self.err(
                v.span(),
                key,
                "[]",
                "the grid is empty: give at least one value",
            ));
        }
        if let Some(bad) = xs.iter().find(|x| !ok(**x)) {
            return Err(self.err(v.span(), key, bad, allowed));
        }
        let mut sorted = xs.clone();
        sorted.sort_by(f64::total_cmp);
        if sorted.windows(2).any(|w| w[0] == w[1]) {
            return Err(self.err(v.span(), key, format!("{xs:?}"), "values must be distinct"));
        }
        Ok(sorted)
    }

    fn validate(&self, raw: RawConfig) -> Result<SweepConfig, ConfigError> {
        let p = &raw.pebbles;
        let cell = self.count(&p.cell_monomers, "pebbles.cell_monomers", 2)?;
        if !cell.is_power_of_two() {
            return Err(self.err(
                p.cell_monomers.span(),
                "pebbles.cell_monomers",
                cell,
                "BCCA needs a power of two (e.g. 256, 2048, 16384)",
            ));
        }
        let pebbles = PebbleConfig {
            cell_monomers: cell as usize,
            eight_cell: p.eight_cell,
            compression_strain_rate: self.positive(
                &p.compression_strain_rate,
                "pebbles.compression_strain_rate",
            )?,
            chain_compression: p.chain_compression,
            dt_over_tc: self.opt_positive(&p.dt_over_tc, "pebbles.dt_over_tc")?,
            relax_max_steps: p
                .relax_max_steps
                .as_ref()
                .map(|s| self.count(s, "pebbles.relax_max_steps", 1))
                .transpose()?,
            relax_kinetic_tolerance: self.opt_positive(
                &p.relax_kinetic_tolerance,
                "pebbles.relax_kinetic_tolerance",
            )?,
            compression_box_motion: match &p.compression_box_motion {
                None => aggregate_gen::DEFAULT_BOX_MOTION,
                Some(v) => match v.get_ref().as_str() {
                    "affine" => aggregate_gen::BoxMotion::Affine,
                    "moving_images" => aggregate_gen::BoxMotion::MovingImages,
                    other => {
                        return Err(self.err(
                            v.span(),
                            "pebbles.compression_box_motion",
                            other,
                            "\"affine\" or \"moving_images\"",
                        ))
                    }
                },
            },
        };

        let c = &raw.collision;
        let dt = self.positive(&c.dt_over_tc, "collision.dt_over_tc")?;
        if dt > 0.5 {
            return Err(self.err(
                c.dt_over_tc.span(),
                "collision.dt_over_tc",
                dt,
                "must be <= 0.5 (the integrator is unstable beyond; 0.05-0.1 is usual)",
            ));
        }
        let k_n = *c.k_n.get_ref();
        if !(k_n.is_finite() && k_n >= 0.0) {
            return Err(self.err(
                c.k_n.span(),
                "collision.k_n",
                k_n,
                "must be finite and >= 0",
            ));
        }
        let collision = CollisionConfig {
            dt_over_tc: dt,
            k_n,
            orientations: self.count(&c.orientations, "collision.orientations", 1)? as u32,
            max_steps: self.count(&c.max_steps, "collision.max_steps", 1)?,
            gap_over_r0: self.opt_positive(&c.gap_over_r0, "collision.gap_over_r0")?,
            check_every_tc: self.opt_positive(&c.check_every_tc, "collision.check_every_tc")?,
            settle_window_tc: self
                .opt_positive(&c.settle_window_tc, "collision.settle_window_tc")?,
            settle_v_rel_frac: self
                .opt_positive(&c.settle_v_rel_frac, "collision.settle_v_rel_frac")?,
            contact_change_tol: c
                .contact_change_tol
                .as_ref()
                .map(|s| self.count(s, "collision.contact_change_tol", 0))
                .transpose()?,
            separation_window_tc: self
                .opt_positive(&c.separation_window_tc, "collision.separation_window_tc")?,
        };

        if raw.materials.get_ref().is_empty() {
            return Err(self.err(
                raw.materials.span(),
                "materials",
                "[]",
                "the grid is empty: add a [[materials]] table",
            ));
        }
        let mut materials = Vec::new();
        for (i, m) in raw.materials.get_ref().iter().enumerate() {
            let spec = m.material.get_ref().clone();
            let resolved = if spec == "ice" || spec == "silicate" {
                spec.clone()
            } else {
                self.src.base_dir.join(&spec).display().to_string()
            };
            let material = Material::from_name_or_file(&resolved).map_err(|e| {
                self.err(
                    m.material.span(),
                    &format!("materials[{i}].material"),
                    &spec,
                    &e.to_string(),
                )
            })?;
            if materials
                .iter()
                .any(|g: &MaterialGrid| g.material.name == material.name)
            {
                return Err(self.err(
                    m.material.span(),
                    &format!("materials[{i}].material"),
                    &spec,
                    "each material may appear once (merge its phi_s and v0 lists)",
                ));
            }
            let phi_s = self.list(
                &m.phi_s,
                &format!("materials[{i}].phi_s"),
                |x| x.is_finite() && x > 0.0 && x < PHI_MAX,
                &format!("each phi_s must be in (0, {PHI_MAX:.4}) (closest packing)"),
            )?;
            let v0_cm_s = self.list(
                &m.v0_cm_s,
                &format!("materials[{i}].v0_cm_s"),
                |x| x.is_finite() && x > 0.0,
                "each v0 must be finite and > 0 (cm/s)",
            )?;
            let compression_strain_rate = self.opt_positive(
                &m.compression_strain_rate,
                &format!("materials[{i}].compression_strain_rate"),
            )?;
            materials.push(MaterialGrid {
                spec,
                material,
                phi_s,
                v0_cm_s,
                compression_strain_rate,
            });
        }

        let f = &raw.fit;
        let v0_min = *f.fiducial_v0_min_cm_s.get_ref();
        if !(v0_min.is_finite() && v0_min >= 0.0) {
            return Err(self.err(
                f.fiducial_v0_min_cm_s.span(),
                "fit.fiducial_v0_min_cm_s",
                v0_min,
                "must be finite and >= 0",
            ));
        }
        let fit = FitConfig {
            materials: f.materials.clone(),
            fiducial_v0_min_cm_s: v0_min,
            c_range: self.range(&f.c_range, "fit.c_range")?,
            c_con_range: self.range(&f.c_con_range, "fit.c_con_range")?,
            c2_range: self.range(&f.c2_range, "fit.c2_range")?,
        };

        Ok(SweepConfig {
            name: raw.name,
            description: raw.description,
            master_seed: raw.master_seed,
            pebbles,
            collision,
            materials,
            fit,
        })
    }
}

impl SweepConfig {
    /// Hash of everything that changes the simulated numbers (not the name, the description or
    /// the fit settings, which only change the analysis): a results folder made under one hash
    /// must not be mixed with points of another.
    pub fn numbers_hash(&self) -> String {
        #[derive(Serialize)]
        struct Numbers<'a> {
            master_seed: u64,
            pebbles: &'a PebbleConfig,
            collision: &'a CollisionConfig,
            materials: Vec<(&'a Material, Option<f64>)>,
        }
        let n = Numbers {
            master_seed: self.master_seed,
            pebbles: &self.pebbles,
            collision: &self.collision,
            materials: self
                .materials
                .iter()
                .map(|m| (&m.material, m.compression_strain_rate))
                .collect(),
        };
        // The grid lists are left out on purpose: adding a v0 to a finished sweep only adds
        // points, and every point is keyed by its own identity.
        let text = serde_json::to_string(&n).unwrap_or_default();
        format!("{:016x}", fnv1a64(text.as_bytes()))
    }
}

/// FNV-1a, 64 bit: a stable hash (std's hashers may change between Rust releases).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn src(text: &str) -> ConfigSource {
        ConfigSource {
            origin: "test.toml".into(),
            text: text.into(),
            base_dir: PathBuf::from("."),
        }
    }

    #[test]
    fn presets_parse() {
        for (name, _) in PRESETS {
            let cfg = ConfigSource::locate(name).unwrap().parse();
            assert!(cfg.is_ok(), "{name}: {cfg:?}");
        }
    }

    #[test]
    fn paper_preset_is_the_paper_grid() {
        let cfg = ConfigSource::locate("paper").unwrap().parse().unwrap();
        assert_eq!(cfg.pebbles.cell_monomers, 16384);
        assert!(cfg.pebbles.eight_cell);
        let names: Vec<_> = cfg
            .materials
            .iter()
            .map(|m| m.material.name.as_str())
            .collect();
        assert_eq!(names, ["ice", "silicate"]);
        for m in &cfg.materials {
            assert_eq!(m.phi_s, [0.1, 0.2, 0.3, 0.4]);
            assert_eq!(m.v0_cm_s, [6.0, 20.0, 60.0, 200.0, 600.0, 2000.0]);
        }
    }

    #[test]
    fn unknown_preset_is_an_error() {
        let e = ConfigSource::locate("nonesuch").unwrap_err();
        assert!(e.to_string().contains("unknown preset 'nonesuch'"));
    }

    fn smoke_with(from: &str, to: &str) -> String {
        let text = PRESETS[0].1;
        assert!(text.contains(from), "smoke preset lacks {from}");
        text.replacen(from, to, 1)
    }

    #[test]
    fn malformed_value_names_key_and_line() {
        let text = smoke_with("dt_over_tc = ", "dt_over_tc = \"fast\" # ");
        let e = src(&text).parse().unwrap_err().to_string();
        let line = text.lines().position(|l| l.contains("\"fast\"")).unwrap() + 1;
        assert!(e.contains(&format!("test.toml:{line}:")), "{e}");
        assert!(e.contains("key `collision.dt_over_tc`"), "{e}");
    }

    #[test]
    fn unknown_key_is_named() {
        let text = smoke_with("[collision]", "[collision]\nv0_typo = 3");
        let e = src(&text).parse().unwrap_err().to_string();
        assert!(e.contains("v0_typo"), "{e}");
    }

    #[test]
    fn empty_grid_is_an_error_with_line() {
        let text = smoke_with("v0_cm_s = [", "v0_cm_s = [] # [");
        let e = src(&text).parse().unwrap_err().to_string();
        assert!(e.contains("v0_cm_s") && e.contains("empty"), "{e}");
        let line = text
            .lines()
            .position(|l| l.contains("v0_cm_s = []"))
            .unwrap()
            + 1;
        assert!(e.contains(&format!(":{line}:")), "{e}");
    }

    #[test]
    fn out_of_range_phi_is_an_error() {
        let text = smoke_with("phi_s = [", "phi_s = [0.9, ");
        let e = src(&text).parse().unwrap_err().to_string();
        assert!(e.contains("phi_s") && e.contains("0.9"), "{e}");
    }

    #[test]
    fn non_power_of_two_cell_is_an_error() {
        let text = smoke_with("cell_monomers = ", "cell_monomers = 1000 # ");
        let e = src(&text).parse().unwrap_err().to_string();
        assert!(e.contains("power of two"), "{e}");
    }

    #[test]
    fn box_motion_is_parsed_checked_and_hashed() {
        let a = ConfigSource::locate("smoke").unwrap().parse().unwrap();
        assert_eq!(
            a.pebbles.compression_box_motion,
            aggregate_gen::BoxMotion::Affine
        );
        let text = smoke_with(
            "compression_box_motion = \"affine\"",
            "compression_box_motion = \"moving_images\"",
        );
        let b = src(&text).parse().unwrap();
        assert_eq!(
            b.pebbles.compression_box_motion,
            aggregate_gen::BoxMotion::MovingImages
        );
        // Different physics: a sweep must not resume across the two.
        assert_ne!(a.numbers_hash(), b.numbers_hash());
        let text = smoke_with(
            "compression_box_motion = \"affine\"",
            "compression_box_motion = \"sideways\"",
        );
        let e = src(&text).parse().unwrap_err().to_string();
        assert!(
            e.contains("compression_box_motion") && e.contains("sideways") && e.contains("affine"),
            "{e}"
        );
    }

    #[test]
    fn hash_ignores_fit_and_grid_lists_but_not_physics() {
        let a = ConfigSource::locate("smoke").unwrap().parse().unwrap();
        let mut b = a.clone();
        b.fit.fiducial_v0_min_cm_s = 1234.0;
        b.materials[0].v0_cm_s.push(1e4);
        assert_eq!(a.numbers_hash(), b.numbers_hash());
        b.collision.dt_over_tc *= 0.5;
        assert_ne!(a.numbers_hash(), b.numbers_hash());
    }
}
