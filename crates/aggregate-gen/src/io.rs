//! File input for this crate; output goes through `jkr_contact::io::write_atomically`.

use std::path::Path;

use crate::error::{AggregateError, Result};

/// Reads a whole file, naming it in the error.
pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| AggregateError::io(path, e))
}
