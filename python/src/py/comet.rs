//! `pebble_contact.comet`: the comet 67P inversion (paper Sect. 5, docs/comet67p.md): the
//! `comet67p` CLI's `table`, `point`, `summary` and `params`, as numpy columns and dicts.

use std::path::PathBuf;

use comet67p::{summarise, summarise_composition, CometParams, Inversion, PebbleComposition};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use super::convert::{py_to_json, table_to_py, to_py};
use super::errors;
use crate::{Column, Table};

/// Params from None (the 67P defaults), a dict of `CometParams` fields (missing ones keep the
/// defaults, as in a params JSON file) or the path of a params JSON file.
fn params_arg(params: Option<&Bound<'_, PyAny>>) -> PyResult<CometParams> {
    let Some(x) = params else {
        return Ok(CometParams::default());
    };
    let p = if x.is_none() {
        CometParams::default()
    } else if x.cast::<PyDict>().is_ok() {
        serde_json::from_value(py_to_json(x, "params")?)
            .map_err(|e| PyValueError::new_err(format!("params dict: {e}")))?
    } else if x.cast::<PyString>().is_ok() || x.hasattr("__fspath__")? {
        let path: PathBuf = x.extract()?;
        CometParams::from_json_file(&path).map_err(errors::comet)?
    } else {
        return Err(PyTypeError::new_err(format!(
            "params: expected None, a dict or a params JSON path, got {}",
            x.get_type().name()?
        )));
    };
    p.validate().map_err(errors::comet)?;
    Ok(p)
}

fn composition(material: &str) -> PyResult<PebbleComposition> {
    material.parse().map_err(errors::comet)
}

/// The effective params (dict; the 67P defaults overridden by `params`), as `comet67p params`.
#[pyfunction]
#[pyo3(signature = (params=None))]
fn params<'py>(py: Python<'py>, params: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
    to_py(py, &params_arg(params)?)
}

/// Rows over the allowed phi_p range at tensile strength `t_agg_pa` (Pa), `points` values of
/// phi_p with both ends: a `Table` of columns `phi_p`, `a_over_rp`, `v0_cm_s`, `p_comp_pa`,
/// `p_cp_pa`, `r_bounce_um` (Eqs. 18-26), as `comet67p table --json`.
#[pyfunction]
#[pyo3(signature = (material, t_agg_pa, points=25, params=None))]
fn table<'py>(
    py: Python<'py>,
    material: &str,
    t_agg_pa: f64,
    points: usize,
    params: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = params_arg(params)?;
    let rows = Inversion::new(&p, composition(material)?)
        .and_then(|inv| inv.table(t_agg_pa, points))
        .map_err(errors::comet)?;
    let col = |f: fn(&comet67p::InversionRow) -> f64| Column::Float(rows.iter().map(f).collect());
    let t = Table {
        columns: vec![
            ("phi_p".into(), col(|r| r.phi_p)),
            ("a_over_rp".into(), col(|r| r.a_over_rp)),
            ("v0_cm_s".into(), col(|r| r.v0_cm_s)),
            ("p_comp_pa".into(), col(|r| r.p_comp_pa)),
            ("p_cp_pa".into(), col(|r| r.p_cp_pa)),
            ("r_bounce_um".into(), col(|r| r.r_bounce_um)),
        ],
    };
    table_to_py(py, &t)
}

/// One row (dict, keys as in `table`) at tensile strength `t_agg_pa` (Pa) and filling factor
/// `phi_p`, as `comet67p point --json`.
#[pyfunction]
#[pyo3(signature = (material, t_agg_pa, phi_p, params=None))]
fn point<'py>(
    py: Python<'py>,
    material: &str,
    t_agg_pa: f64,
    phi_p: f64,
    params: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = params_arg(params)?;
    let row = Inversion::new(&p, composition(material)?)
        .and_then(|inv| inv.evaluate(t_agg_pa, phi_p))
        .map_err(errors::comet)?;
    to_py(py, &row)
}

/// The paper's headline numbers (dict), both compositions (`material=None`, keys `params`,
/// `p_c_pa`, `diameter_for_p_c_100_pa_km`, `materials`) or one, as `comet67p summary --json`.
#[pyfunction]
#[pyo3(signature = (material=None, params=None))]
fn summary<'py>(
    py: Python<'py>,
    material: Option<&str>,
    params: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = params_arg(params)?;
    match material {
        Some(m) => to_py(
            py,
            &summarise_composition(&p, composition(m)?).map_err(errors::comet)?,
        ),
        None => to_py(py, &summarise(&p).map_err(errors::comet)?),
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(params, m)?)?;
    m.add_function(wrap_pyfunction!(table, m)?)?;
    m.add_function(wrap_pyfunction!(point, m)?)?;
    m.add_function(wrap_pyfunction!(summary, m)?)?;
    Ok(())
}
