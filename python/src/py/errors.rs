//! Rust errors as Python exceptions with the Rust message: files that cannot be read or written
//! are `OSError` (`FileNotFoundError`, `PermissionError`, `IsADirectoryError` where the kind
//! says so), everything else is `ValueError`.

use std::io::ErrorKind;

use aggregate_gen::AggregateError;
use comet67p::CometError;
use contact_model::ModelError;
use jkr_contact::MaterialError;
use pyo3::exceptions::{
    PyFileNotFoundError, PyIsADirectoryError, PyOSError, PyPermissionError, PyValueError,
};
use pyo3::PyErr;

use crate::ReadError;

/// An `OSError` subclass chosen by the I/O error kind.
pub(crate) fn os_error(kind: ErrorKind, msg: String) -> PyErr {
    match kind {
        ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
        ErrorKind::PermissionDenied => PyPermissionError::new_err(msg),
        ErrorKind::IsADirectory => PyIsADirectoryError::new_err(msg),
        _ => PyOSError::new_err(msg),
    }
}

pub(crate) fn material(e: MaterialError) -> PyErr {
    match &e {
        MaterialError::Io { source, .. } => os_error(source.kind(), e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

pub(crate) fn model(e: ModelError) -> PyErr {
    match e {
        ModelError::Material(m) => material(m),
        ModelError::Output { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

pub(crate) fn comet(e: CometError) -> PyErr {
    match e {
        CometError::Material(m) => material(m),
        CometError::ParamsIo { ref source, .. } => os_error(source.kind(), e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

pub(crate) fn aggregate(e: AggregateError) -> PyErr {
    match e {
        AggregateError::Io { ref source, .. } => os_error(source.kind(), e.to_string()),
        AggregateError::Material(m) => material(m),
        _ => PyValueError::new_err(e.to_string()),
    }
}

pub(crate) fn read(e: ReadError) -> PyErr {
    match &e {
        ReadError::Io { source, .. } => os_error(source.kind(), e.to_string()),
        ReadError::Format { .. } => PyValueError::new_err(e.to_string()),
    }
}
