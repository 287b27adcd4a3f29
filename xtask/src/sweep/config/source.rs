//! Where a configuration comes from: a committed preset or a TOML file.

use std::path::{Path, PathBuf};

use super::error::ConfigError;

/// The committed presets, embedded so that `--preset quick` works from any directory.
pub const PRESETS: &[(&str, &str)] = &[
    ("smoke", include_str!("../../../presets/smoke.toml")),
    ("quick", include_str!("../../../presets/quick.toml")),
    ("fiducial", include_str!("../../../presets/fiducial.toml")),
    ("paper", include_str!("../../../presets/paper.toml")),
];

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
}
