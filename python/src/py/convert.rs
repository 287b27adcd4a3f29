//! Conversions between Python objects and the crates' data: JSON values (the serde form every
//! result type already has, so new fields such as a fit's `ci95_low` appear without binding
//! code), and tables as `pebble_contact.Table` of numpy columns.

use numpy::IntoPyArray;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use pyo3::IntoPyObjectExt;
use serde_json::Value;

use crate::{Column, Table};

/// A JSON value as plain Python objects (dict, list, float, int, str, bool, None).
pub(crate) fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    match v {
        Value::Null => Ok(py.None().into_bound(py)),
        Value::Bool(b) => b.into_bound_py_any(py),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_bound_py_any(py)
            } else if let Some(u) = n.as_u64() {
                u.into_bound_py_any(py)
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)
            }
        }
        Value::String(s) => s.into_bound_py_any(py),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_bound_py_any(py)
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            Ok(d.into_any())
        }
    }
}

/// Any serialisable result as Python objects (through its serde form).
pub(crate) fn to_py<'py, T: serde::Serialize>(
    py: Python<'py>,
    v: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(v)
        .map_err(|e| PyValueError::new_err(format!("cannot convert the result: {e}")))?;
    json_to_py(py, &value)
}

/// A Python object of JSON types (dict with str keys, list, tuple, str, int, float, bool,
/// None; numpy scalars through `float()`) as a JSON value. `what` names it in errors.
pub(crate) fn py_to_json(x: &Bound<'_, PyAny>, what: &str) -> PyResult<Value> {
    if x.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = x.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(i) = x.cast::<PyInt>() {
        if let Ok(v) = i.extract::<i64>() {
            return Ok(Value::from(v));
        }
        if let Ok(v) = i.extract::<u64>() {
            return Ok(Value::from(v));
        }
    }
    if let Ok(s) = x.cast::<PyString>() {
        return Ok(Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = x.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "{what}: keys must be str, got {}",
                    k.repr().map_or_else(|_| "?".into(), |r| r.to_string())
                ))
            })?;
            let value = py_to_json(&v, &format!("{what}[{key:?}]"))?;
            map.insert(key, value);
        }
        return Ok(Value::Object(map));
    }
    if x.cast::<PyList>().is_ok() || x.cast::<PyTuple>().is_ok() {
        let items = x
            .try_iter()?
            .enumerate()
            .map(|(k, item)| py_to_json(&item?, &format!("{what}[{k}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(Value::Array(items));
    }
    if x.cast::<PyFloat>().is_ok() || x.hasattr("__float__")? {
        let v: f64 = x.extract()?;
        // JSON has no NaN or infinity: say which value, rather than a parse error later.
        return serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| PyValueError::new_err(format!("{what} = {v} is not a finite number")));
    }
    Err(PyTypeError::new_err(format!(
        "{what}: expected a JSON-like value (dict, list, str, number, bool, None), got {}",
        x.get_type().name()?
    )))
}

/// A table as `pebble_contact.Table`: a dict of numpy columns (int64, uint64, float64, bool) or
/// lists of str, in file order.
pub(crate) fn table_to_py<'py>(py: Python<'py>, t: &Table) -> PyResult<Bound<'py, PyAny>> {
    let d = PyDict::new(py);
    for (name, col) in &t.columns {
        let v = match col {
            Column::Int(v) => v.clone().into_pyarray(py).into_any(),
            Column::UInt(v) => v.clone().into_pyarray(py).into_any(),
            Column::Float(v) => v.clone().into_pyarray(py).into_any(),
            Column::Bool(v) => v.clone().into_pyarray(py).into_any(),
            Column::Str(v) => PyList::new(py, v)?.into_any(),
        };
        d.set_item(name, v)?;
    }
    py.import("pebble_contact._table")?
        .getattr("Table")?
        .call1((d,))
}
