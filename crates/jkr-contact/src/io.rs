//! The workspace's one atomic file writer: every output file appears complete or not at all
//! (`docs/formats.md`). It lives here because every other crate depends on jkr-contact.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Why an atomic write failed; names the file that was being written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// Creating, writing, syncing or renaming the temporary file failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file that was to be written.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
}

/// Writes `bytes` to `path` through a temporary file in the same folder, fsync, then rename, so
/// a crash or a full disk never leaves a half-written file. The file gets the mode
/// `File::create` would give (0o666 less the umask, usually 0o644), not tempfile's 0o600.
/// The folder must exist; on error no temporary file is left behind.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let err = |source| WriteError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".pebble-contact-").suffix(".tmp");
    // The mode is applied at creation, so the kernel subtracts the umask as for File::create.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(err)?;
    tmp.write_all(bytes).map_err(err)?;
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Names in `dir` (sorted), to see that no temporary file is left.
    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn writes_the_content_and_replaces_an_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        write_atomically(&path, b"first").unwrap();
        write_atomically(&path, b"second, longer").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second, longer");
        assert_eq!(entries(dir.path()), vec!["out.json".to_string()]);
    }

    #[cfg(unix)]
    #[test]
    fn mode_is_that_of_file_create() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let reference = dir.path().join("reference");
        std::fs::File::create(&reference).unwrap();
        let path = dir.path().join("out");
        write_atomically(&path, b"x").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        // Under the usual umask 022 both are 0o644; tempfile alone would give 0o600.
        assert_eq!(mode(&path), mode(&reference));
    }

    #[test]
    fn missing_folder_is_an_error_naming_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no-such-folder").join("out.json");
        let e = write_atomically(&path, b"x").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(&path.display().to_string()), "{msg}");
        assert!(!path.exists());
        assert_eq!(entries(dir.path()), Vec::<String>::new());
    }

    #[test]
    fn failed_rename_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        // A non-empty folder where the file should go: the rename over it fails.
        let path = dir.path().join("taken");
        std::fs::create_dir(&path).unwrap();
        std::fs::write(path.join("inside"), b"keep").unwrap();
        let e = write_atomically(&path, b"x").unwrap_err();
        assert!(e.to_string().contains("taken"), "{e}");
        assert_eq!(entries(dir.path()), vec!["taken".to_string()]);
        assert_eq!(std::fs::read(path.join("inside")).unwrap(), b"keep");
    }
}
