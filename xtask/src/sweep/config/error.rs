//! Why a configuration could not be used.

/// Why a configuration could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// `--preset NAME` that is neither a committed preset nor an existing file.
    #[error(
        "unknown preset '{0}': use smoke, quick, fiducial, paper or the path of a TOML config file"
    )]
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
