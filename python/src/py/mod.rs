//! The PyO3 module `pebble_contact._native` (re-exported by `pebble_contact/__init__.py`):
//! one submodule per job, each a thin wrapper of a library crate (docs/python.md).

use pyo3::prelude::*;

mod comet;
mod convert;
mod errors;
mod material;
mod model;
mod readers;
mod vector;

/// Registers `Material` and the submodules `contact_model`, `comet`, `readers`.
#[pymodule]
#[pyo3(name = "_native")]
fn pebble_contact(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("GIT_REVISION", jkr_contact::GIT_REVISION)?;
    m.add_class::<material::PyMaterial>()?;
    for (name, register) in [
        (
            "contact_model",
            model::register as fn(&Bound<'_, PyModule>) -> PyResult<()>,
        ),
        ("comet", comet::register),
        ("readers", readers::register),
    ] {
        let sub = PyModule::new(py, name)?;
        register(&sub)?;
        m.add_submodule(&sub)?;
    }
    Ok(())
}
