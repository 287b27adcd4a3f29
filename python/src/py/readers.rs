//! `pebble_contact.readers`: the project's files as numpy arrays and dicts: an aggregate file
//! (docs/formats.md), a collision run folder (docs/collisions.md), a sweep folder's points table
//! (docs/sweep.md), any of the project's CSV tables.

use std::path::PathBuf;

use aggregate_gen::Aggregate;
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{json_to_py, table_to_py, to_py};
use super::errors;
use crate::{CollisionRun, SweepResults, Table};

/// An (n, k) numpy array from rows of k values.
fn rows_array<'py, T: numpy::Element + Copy, const K: usize>(
    py: Python<'py>,
    rows: impl ExactSizeIterator<Item = [T; K]>,
) -> PyResult<Bound<'py, PyAny>> {
    let n = rows.len();
    let flat: Vec<T> = rows.flatten().collect();
    let a = Array2::from_shape_vec((n, K), flat)
        .map_err(|e| PyValueError::new_err(format!("array shape: {e}")))?;
    Ok(a.into_pyarray(py).into_any())
}

/// An aggregate file as a dict: `positions_cm`, `velocities_cm_s`, `angular_velocities_rad_s`
/// ((N, 3) float64), `radii_cm` ((N,), every monomer r0), `contacts` ((M, 2) int64: i < j),
/// `contact_shift` ((M, 3) int32 periodic image of j), `n_i`, `n_j` ((M, 3) contact pointers),
/// `twist_rad` ((M,)), and `material`, `box_side_cm`, `seed`, `format_version`, `provenance`.
/// OSError when unreadable, ValueError when not a valid aggregate.
#[pyfunction]
fn read_aggregate<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let agg = Aggregate::read(&path).map_err(errors::aggregate)?;
    let s = &agg.state;
    let d = PyDict::new(py);
    let v3 = |v: &[glam::DVec3]| rows_array(py, v.iter().map(|p| p.to_array()));
    d.set_item("positions_cm", v3(&s.positions_cm)?)?;
    d.set_item("velocities_cm_s", v3(&s.velocities_cm_s)?)?;
    d.set_item("angular_velocities_rad_s", v3(&s.angular_velocities_rad_s)?)?;
    d.set_item(
        "radii_cm",
        vec![agg.material.r0_cm; s.positions_cm.len()].into_pyarray(py),
    )?;
    let c = &s.contacts;
    d.set_item(
        "contacts",
        rows_array(py, c.iter().map(|r| [r.i as i64, r.j as i64]))?,
    )?;
    d.set_item("contact_shift", rows_array(py, c.iter().map(|r| r.shift))?)?;
    d.set_item("n_i", rows_array(py, c.iter().map(|r| r.n_i.to_array()))?)?;
    d.set_item("n_j", rows_array(py, c.iter().map(|r| r.n_j.to_array()))?)?;
    d.set_item(
        "twist_rad",
        c.iter()
            .map(|r| r.twist_rad)
            .collect::<Vec<f64>>()
            .into_pyarray(py),
    )?;
    d.set_item("material", to_py(py, &agg.material)?)?;
    d.set_item("box_side_cm", agg.box_side_cm)?;
    d.set_item("seed", agg.seed)?;
    d.set_item("format_version", agg.format_version)?;
    d.set_item("provenance", to_py(py, &agg.provenance)?)?;
    Ok(d)
}

/// A collision run folder (`collision-sim run --out DIR`) as a dict: `summary` (summary.json),
/// `contact_points` (Table: i, j, x_cm, y_cm, z_cm), `connections` (Table, the Fig. 5 series).
#[pyfunction]
fn read_collision<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let run = CollisionRun::read(&path).map_err(errors::read)?;
    let d = PyDict::new(py);
    d.set_item("summary", json_to_py(py, &run.summary)?)?;
    d.set_item("contact_points", table_to_py(py, &run.contact_points)?)?;
    d.set_item("connections", table_to_py(py, &run.connections)?)?;
    Ok(d)
}

/// A sweep's points table as a `Table` (dict of columns; `.to_pandas()`), from the preset
/// folder (`sweep-out/<preset>`), its `results/` folder or `points.csv` itself. The table's
/// `fits` attribute holds `fits.json` beside it (dict, or None), `path` the file read.
#[pyfunction]
fn read_sweep<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let s = SweepResults::read(&path).map_err(errors::read)?;
    let t = table_to_py(py, &s.points)?;
    let fits = match &s.fits {
        Some(v) => json_to_py(py, v)?,
        None => py.None().into_bound(py),
    };
    t.setattr("fits", fits)?;
    t.setattr("path", s.points_path.display().to_string())?;
    Ok(t)
}

/// Any CSV table with a header as a `Table` of typed columns (int64, uint64, float64, bool,
/// or lists of str).
#[pyfunction]
fn read_table<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    table_to_py(py, &Table::read_csv(&path).map_err(errors::read)?)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read_aggregate, m)?)?;
    m.add_function(wrap_pyfunction!(read_collision, m)?)?;
    m.add_function(wrap_pyfunction!(read_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(read_table, m)?)?;
    Ok(())
}
