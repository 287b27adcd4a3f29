//! Parsing and validation: TOML text to [`SweepConfig`], every range-checked value reported
//! with its origin, line and key.

use std::ops::Range;

use jkr_contact::engine::MAX_DT_OVER_TC;
use jkr_contact::Material;
use toml::Spanned;

use super::error::ConfigError;
use super::raw::RawConfig;
use super::schema::{
    CollisionConfig, FitConfig, MaterialGrid, PebbleConfig, SweepConfig, MAX_REALIZATIONS,
};
use super::source::ConfigSource;

/// Closest packing of equal spheres, sqrt(2) pi / 6: a filling factor the model cannot exceed.
pub const PHI_MAX: f64 = 0.740_480_489_693_061;

impl ConfigSource {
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
    /// Checks that `name` (the config's name, a material's name) can be a folder name in the
    /// results folder: the sweep writes `sweep-out/<name>` and `points/<material>_...`, so a
    /// name with a path separator or `..` could write outside the chosen output folder.
    fn file_name(&self, span: Range<usize>, key: &str, n: &str) -> Result<(), ConfigError> {
        let ok = !n.is_empty()
            && n.len() <= 100
            && !n.starts_with('.')
            && n.chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
        if ok {
            return Ok(());
        }
        Err(self.err(
            span,
            key,
            format!("{n:?}"),
            "names become folder names: use 1-100 of A-Z a-z 0-9 _ - . (not starting with '.'; \
             no '/' or '..')",
        ))
    }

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

    /// An optional time step in t_c: positive and at most the engine's stability limit.
    fn opt_dt(&self, v: &Option<Spanned<f64>>, key: &str) -> Result<Option<f64>, ConfigError> {
        let dt = self.opt_positive(v, key)?;
        match (v, dt) {
            (Some(v), Some(x)) if x > MAX_DT_OVER_TC => Err(self.err(
                v.span(),
                key,
                x,
                &format!("must be <= {MAX_DT_OVER_TC} (the engine's stability limit)"),
            )),
            _ => Ok(dt),
        }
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
        self.file_name(raw.name.span(), "name", raw.name.get_ref())?;
        let pebbles = PebbleConfig {
            cell_monomers: cell as usize,
            eight_cell: p.eight_cell,
            compression_strain_rate: self.positive(
                &p.compression_strain_rate,
                "pebbles.compression_strain_rate",
            )?,
            chain_compression: p.chain_compression,
            dt_over_tc: self.opt_dt(&p.dt_over_tc, "pebbles.dt_over_tc")?,
            relax_max_steps: p
                .relax_max_steps
                .as_ref()
                .map(|s| self.count(s, "pebbles.relax_max_steps", 1))
                .transpose()?,
            relax_kinetic_tolerance: self.opt_positive(
                &p.relax_kinetic_tolerance,
                "pebbles.relax_kinetic_tolerance",
            )?,
            realizations: match &p.realizations {
                None => 1,
                Some(v) if *v.get_ref() > i64::from(MAX_REALIZATIONS) => {
                    return Err(self.err(
                        v.span(),
                        "pebbles.realizations",
                        v.get_ref(),
                        &format!("must be an integer in [1, {MAX_REALIZATIONS}]"),
                    ))
                }
                Some(v) => self.count(v, "pebbles.realizations", 1)? as u32,
            },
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
        if dt > MAX_DT_OVER_TC {
            return Err(self.err(
                c.dt_over_tc.span(),
                "collision.dt_over_tc",
                dt,
                &format!(
                    "must be <= {MAX_DT_OVER_TC} (the engine's stability limit; 0.05-0.1 is usual)"
                ),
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
        // The limits every entry point shares (docs/physics.md §2.1).
        if let Err(e) = jkr_contact::limits::check_damping(k_n, dt) {
            return Err(self.err(c.k_n.span(), "collision.k_n", k_n, &e.to_string()));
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
            self.file_name(
                m.material.span(),
                &format!("materials[{i}].material"),
                &material.name,
            )?;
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
            let speed = material
                .constants()
                .map_err(|e| e.to_string())
                .and_then(|consts| {
                    v0_cm_s.iter().try_for_each(|&v| {
                        jkr_contact::limits::check_relative_speed("v0_cm_s", v, &consts, dt)
                            .map_err(|e| e.to_string())
                    })
                });
            if let Err(e) = speed {
                return Err(self.err(
                    m.v0_cm_s.span(),
                    &format!("materials[{i}].v0_cm_s"),
                    format!("{:?}", v0_cm_s),
                    &e,
                ));
            }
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
        for name in f.materials.get_ref() {
            if !materials.iter().any(|g| &g.material.name == name) {
                let grid: Vec<&str> = materials.iter().map(|g| g.material.name.as_str()).collect();
                return Err(self.err(
                    f.materials.span(),
                    "fit.materials",
                    format!("{:?}", f.materials.get_ref()),
                    &format!(
                        "fit material '{name}' is not in the grid; each must be one of the \
                         [[materials]]: {}",
                        grid.join(", ")
                    ),
                ));
            }
        }
        let fit = FitConfig {
            materials: f.materials.get_ref().clone(),
            fiducial_v0_min_cm_s: v0_min,
            c_range: self.range(&f.c_range, "fit.c_range")?,
            c_con_range: self.range(&f.c_con_range, "fit.c_con_range")?,
            c2_range: self.range(&f.c2_range, "fit.c2_range")?,
        };

        Ok(SweepConfig {
            name: raw.name.get_ref().clone(),
            description: raw.description,
            master_seed: raw.master_seed,
            pebbles,
            collision,
            materials,
            fit,
        })
    }
}
