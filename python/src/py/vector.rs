//! Vectorisation: a scalar argument gives a Python float, anything array-like (numpy array,
//! list, tuple) gives a numpy array of its shape, element by element through the same Rust call.

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{Element, IntoPyArray, PyArrayDyn, PyArrayMethods, PyUntypedArray};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};
use pyo3::IntoPyObjectExt;

/// The results of one call per input element, with the input's shape.
pub(crate) enum Mapped<T> {
    /// The input was a scalar.
    Scalar(T),
    /// The input was array-like: results in C order, and the shape.
    Array(Vec<T>, Vec<usize>),
}

/// Calls `f` on `x` (a number) or on each element of `x` (array-like, converted with
/// `numpy.asarray(x, dtype=float64)`). An element's error names its index.
pub(crate) fn map<T>(
    x: &Bound<'_, PyAny>,
    name: &str,
    f: impl Fn(f64) -> PyResult<T>,
) -> PyResult<Mapped<T>> {
    let py = x.py();
    let array_like = x.cast::<PyUntypedArray>().is_ok()
        || x.cast::<PyList>().is_ok()
        || x.cast::<PyTuple>().is_ok();
    if !array_like {
        let v: f64 = x.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{name}: expected a number or an array of numbers, got {}",
                x.get_type()
                    .name()
                    .map_or_else(|_| "?".into(), |n| n.to_string())
            ))
        })?;
        return f(v).map(Mapped::Scalar);
    }
    let np = py.import("numpy")?;
    let kwargs = pyo3::types::PyDict::new(py);
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    let arr = np
        .call_method("asarray", (x,), Some(&kwargs))
        .map_err(|e| PyValueError::new_err(format!("{name}: not an array of numbers: {e}")))?;
    let arr = arr.cast::<PyArrayDyn<f64>>()?.readonly();
    let view = arr.as_array();
    let shape = view.shape().to_vec();
    let mut out = Vec::with_capacity(view.len());
    for (k, &v) in view.iter().enumerate() {
        out.push(f(v).map_err(|e| {
            let msg = e.value(py).to_string();
            let err = PyErr::from_type(e.get_type(py), format!("{name}[{k}] (flat index): {msg}"));
            err
        })?);
    }
    Ok(Mapped::Array(out, shape))
}

impl<T> Mapped<T> {
    /// One field of the results: a Python scalar, or a numpy array of the input's shape.
    pub(crate) fn field<'py, E>(
        &self,
        py: Python<'py>,
        get: impl Fn(&T) -> E,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        E: Element + IntoPyObject<'py>,
    {
        match self {
            Mapped::Scalar(t) => get(t).into_bound_py_any(py),
            Mapped::Array(v, shape) => {
                let data: Vec<E> = v.iter().map(get).collect();
                let a = ArrayD::from_shape_vec(IxDyn(shape), data)
                    .map_err(|e| PyValueError::new_err(format!("array shape: {e}")))?;
                Ok(a.into_pyarray(py).into_any())
            }
        }
    }
}
