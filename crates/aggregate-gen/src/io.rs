//! Atomic file output: every file this crate writes appears complete or not at all.

use std::io::Write;
use std::path::Path;

use crate::error::{AggregateError, Result};

/// Writes `bytes` to `path` through a temporary file in the same directory, then renames it
/// into place, so a crash or a full disk never leaves a half-written file behind (mode 0644
/// on Unix). Public for the crates that write aggregate-like state files next to this one's.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".aggregate-gen-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(|e| AggregateError::io(path, e))?;
    // tempfile creates 0600 files; outputs are ordinary data files.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(|e| AggregateError::io(path, e))?;
    }
    tmp.write_all(bytes)
        .and_then(|_| tmp.as_file_mut().sync_all())
        .map_err(|e| AggregateError::io(path, e))?;
    tmp.persist(path)
        .map_err(|e| AggregateError::io(path, e.error))?;
    Ok(())
}

/// Reads a whole file, naming it in the error.
pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| AggregateError::io(path, e))
}
