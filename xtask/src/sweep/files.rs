//! The results folder's error type and its file primitives: atomic writes (through
//! `jkr_contact::io::write_atomically`) and JSON reads, shared by `store`, `integrity` and
//! `lock` (re-exported by `store`).

use std::fs;
use std::path::{Path, PathBuf};

use serde::{de::DeserializeOwned, Serialize};

/// Errors of the results folder.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// Filesystem error with the path.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// A JSON file that does not parse.
    #[error("{path}: malformed JSON: {source}")]
    Json {
        /// The path.
        path: PathBuf,
        /// The error.
        source: serde_json::Error,
    },
    /// The folder was made by a different config.
    #[error(
        "results folder {dir} was made by a different configuration (config hash {found}, this \
         config {expected}); its points cannot be mixed with this config's. Use another --out, or \
         --force to move it aside to {dir}.stale-N and start fresh"
    )]
    ConfigMismatch {
        /// The folder.
        dir: PathBuf,
        /// Hash in the manifest.
        found: String,
        /// Hash of this config.
        expected: String,
    },
    /// `--merge` on a folder that was never a sweep.
    #[error("{0} is not a sweep results folder (no manifest.json)")]
    NotASweep(PathBuf),
    /// Another live run holds the folder (or this shard of it).
    #[error(
        "{dir} is in use by another sweep ({holder}); wait for it to finish. If no such run \
         exists any more, delete {file}"
    )]
    Locked {
        /// The results folder.
        dir: PathBuf,
        /// Who holds it.
        holder: String,
        /// The lock file.
        file: PathBuf,
    },
    /// `--out` cannot be written.
    #[error("cannot write to the results folder {dir}: {source}")]
    Unwritable {
        /// The folder.
        dir: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// A grid point with no published result.
    #[error("point {id} has no result")]
    Missing {
        /// Point id.
        id: String,
    },
    /// A published unit whose files do not verify against its checksums.
    #[error("{id}: stored files do not verify ({reason}); rerun the sweep (its shard) to redo it")]
    Unverified {
        /// Unit id.
        id: String,
        /// What failed.
        reason: String,
    },
    /// `--out` names a non-empty folder that is not a sweep.
    #[error(
        "{0} is not empty and is not a sweep results folder (no manifest.json); use another \
         --out, or --force to move it aside and start fresh"
    )]
    NotEmpty(PathBuf),
}

/// Attaches the path to an I/O error.
pub fn io<T>(path: &Path, r: std::io::Result<T>) -> Result<T, StoreError> {
    r.map_err(|source| StoreError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Creates the folder, then writes `bytes` to `path` with `jkr_contact::io::write_atomically`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    io(dir, fs::create_dir_all(dir))?;
    jkr_contact::io::write_atomically(path, bytes).map_err(|e| {
        let jkr_contact::io::WriteError::Io { path, source } = e;
        StoreError::Io { path, source }
    })
}

/// Pretty JSON, atomically.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), StoreError> {
    let text = serde_json::to_string_pretty(value).map_err(|source| StoreError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    write_atomic(path, text.as_bytes())
}

/// Reads JSON.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T, StoreError> {
    let text = io(path, fs::read_to_string(path))?;
    serde_json::from_str(&text).map_err(|source| StoreError::Json {
        path: path.to_path_buf(),
        source,
    })
}
