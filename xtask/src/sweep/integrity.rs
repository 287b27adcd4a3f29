//! Checksums of stored folders: every published unit (a pebble, a point) and the report's
//! `results/` and `report/` carry a `checksums.json` with the size and FNV-1a 64 hash of each
//! of their files, written last; a folder whose files do not verify is never used
//! (`docs/sweep.md`, "Resume, crash safety, determinism"; `docs/formats.md`).

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::config::fnv1a64;
use super::files::{self as store, StoreError};

/// The sidecar file of a sealed folder.
pub const CHECKSUM_FILE: &str = "checksums.json";

/// Schema version of [`Checksums`].
const CHECKSUM_SCHEMA: u32 = 1;

/// Size and hash of one file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileSum {
    /// Length in bytes.
    pub bytes: u64,
    /// FNV-1a 64 of the bytes, 16 hex digits.
    pub fnv1a64: String,
}

/// What `checksums.json` holds: every file of the folder (paths relative to it, `/`-separated).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checksums {
    /// Schema version.
    pub schema_version: u32,
    /// Relative path -> size and hash.
    pub files: BTreeMap<String, FileSum>,
}

fn sum(bytes: &[u8]) -> FileSum {
    FileSum {
        bytes: bytes.len() as u64,
        fnv1a64: format!("{:016x}", fnv1a64(bytes)),
    }
}

/// Every regular file under `dir` except dot-files (atomic writes in progress) and the
/// checksum file itself, by relative path.
fn list(dir: &Path, prefix: &str, out: &mut Vec<String>) -> Result<(), StoreError> {
    for entry in store::io(dir, fs::read_dir(dir))? {
        let entry = store::io(dir, entry)?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') || (prefix.is_empty() && name == CHECKSUM_FILE) {
            continue;
        }
        let rel = format!("{prefix}{name}");
        let kind = store::io(&entry.path(), entry.file_type())?;
        if kind.is_dir() {
            list(&entry.path(), &format!("{rel}/"), out)?;
        } else if kind.is_file() {
            out.push(rel);
        }
    }
    Ok(())
}

/// Writes `dir/checksums.json` covering every file now in `dir`.
pub fn seal(dir: &Path) -> Result<(), StoreError> {
    let mut names = Vec::new();
    list(dir, "", &mut names)?;
    let mut files = BTreeMap::new();
    for rel in names {
        let path = dir.join(&rel);
        let bytes = store::io(&path, fs::read(&path))?;
        files.insert(rel, sum(&bytes));
    }
    store::write_json(
        &dir.join(CHECKSUM_FILE),
        &Checksums {
            schema_version: CHECKSUM_SCHEMA,
            files,
        },
    )
}

/// Checks that `dir` is sealed, that every file its `checksums.json` lists has the recorded
/// size and hash, and that the `required` files are among them. The error says what failed.
pub fn verify(dir: &Path, required: &[&str]) -> Result<(), String> {
    let path = dir.join(CHECKSUM_FILE);
    if !path.is_file() {
        return Err(format!(
            "no {CHECKSUM_FILE} (unfinished or written by an older xtask)"
        ));
    }
    let sums: Checksums = store::read_json(&path).map_err(|e| e.to_string())?;
    for r in required {
        if !sums.files.contains_key(*r) {
            return Err(format!("{CHECKSUM_FILE} does not cover {r}"));
        }
    }
    for (rel, want) in &sums.files {
        let bytes = fs::read(dir.join(rel)).map_err(|e| format!("{rel}: {e}"))?;
        let got = sum(&bytes);
        if got.bytes != want.bytes {
            return Err(format!(
                "{rel}: {} bytes, {} recorded (truncated or edited)",
                got.bytes, want.bytes
            ));
        }
        if got.fnv1a64 != want.fnv1a64 {
            return Err(format!("{rel}: checksum mismatch (edited or garbled)"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sealed_folder_verifies_and_each_damage_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        fs::write(d.join("result.json"), "{\"a\": 1}").unwrap();
        fs::create_dir_all(d.join("sub")).unwrap();
        fs::write(d.join("sub/x.csv"), "1,2\n").unwrap();
        assert!(verify(d, &["result.json"])
            .unwrap_err()
            .contains("no checksums.json"));
        seal(d).unwrap();
        verify(d, &["result.json", "sub/x.csv"]).unwrap();
        assert!(verify(d, &["other.json"])
            .unwrap_err()
            .contains("does not cover"));

        fs::write(d.join("result.json"), "{\"a\": 2}").unwrap();
        assert!(verify(d, &[]).unwrap_err().contains("checksum mismatch"));
        fs::write(d.join("result.json"), "{\"a\"").unwrap();
        assert!(verify(d, &[]).unwrap_err().contains("truncated"));
        fs::remove_file(d.join("result.json")).unwrap();
        assert!(verify(d, &[]).unwrap_err().contains("result.json"));
        fs::write(d.join(CHECKSUM_FILE), "{garbled").unwrap();
        assert!(verify(d, &[]).unwrap_err().contains("malformed JSON"));
    }
}
