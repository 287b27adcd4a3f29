//! `pebble_contact.contact_model`: the analytic contact model (paper Sect. 3, App. A-D;
//! docs/contact-model.md), vectorised over the velocity or a/r_p argument, and the fits of
//! C, C_con, C_2 (App. C). Same code path as the `contact-model` CLI, so the same bits.

use std::io::ErrorKind;
use std::path::PathBuf;

use contact_model::{
    fit_c, fit_c2, fit_c_con, ContactModel, FitOptions, FitTarget, Model, ModelError, Selection,
    C2_DEFAULT, C_CON_DEFAULT, C_DEFAULT, PHI_MAX,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::to_py;
use super::errors;
use super::material::material_arg;
use super::vector::{map, Mapped};

/// The model of the CLI's `--material --phi-s --c --c-con --model` (contact-model main.rs).
fn build(
    material: &Bound<'_, PyAny>,
    phi_s: f64,
    c: Option<f64>,
    c_con: Option<f64>,
    model: u8,
) -> PyResult<ContactModel> {
    let material = material_arg(material)?;
    let model = match model {
        1 => Model::One,
        2 => Model::Two,
        other => {
            return Err(PyValueError::new_err(format!(
                "model = {other} is out of range: allowed 1 (C a^3, Eq. 6/14) or 2 (C_2 a^2 delta, App. A)"
            )))
        }
    };
    let c = c.unwrap_or(model.default_constant());
    let mut m = ContactModel::new(&material, phi_s)
        .and_then(|m| m.with_model_and_c(model, c))
        .map_err(errors::model)?;
    if let Some(c_con) = c_con {
        m = m.with_c_con(c_con).map_err(errors::model)?;
    }
    Ok(m)
}

/// `f` over `x` as floats (scalar in, float out; array in, array out).
fn floats<'py>(
    x: &Bound<'py, PyAny>,
    name: &str,
    f: impl Fn(f64) -> Result<f64, ModelError>,
) -> PyResult<Bound<'py, PyAny>> {
    map(x, name, |v| f(v).map_err(errors::model))?.field(x.py(), |y| *y)
}

/// a/r_p at collision velocity v0 (cm/s): the inverse of Eq. 14 (A4 for model 2), as
/// `contact-model contact` prints it. Beyond the reachable v0 the model's limit a/r_p comes
/// back (see `contact()['saturated']`); `strict=True` raises ValueError there instead.
#[pyfunction]
#[pyo3(signature = (material, phi_s, v0_cm_s, *, c=None, c_con=None, model=1, strict=false))]
#[allow(clippy::too_many_arguments)]
fn a_over_rp<'py>(
    material: &Bound<'py, PyAny>,
    phi_s: f64,
    v0_cm_s: &Bound<'py, PyAny>,
    c: Option<f64>,
    c_con: Option<f64>,
    model: u8,
    strict: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let m = build(material, phi_s, c, c_con, model)?;
    if strict {
        floats(v0_cm_s, "v0_cm_s", |v| m.a_over_rp(v))
    } else {
        floats(v0_cm_s, "v0_cm_s", |v| m.contact(v).map(|s| s.a_over_rp))
    }
}

/// The inverse at v0 (cm/s) as a dict: `a_over_rp`, `phi_e` (Eq. 6), `n_con_norm`
/// = N_con (r_p/r0)^-2 (Eq. 15) and `saturated` (v0 beyond the reachable maximum), each a
/// float/bool or an array of v0's shape; the CLI's `contact --json`.
#[pyfunction]
#[pyo3(signature = (material, phi_s, v0_cm_s, *, c=None, c_con=None, model=1))]
fn contact<'py>(
    material: &Bound<'py, PyAny>,
    phi_s: f64,
    v0_cm_s: &Bound<'py, PyAny>,
    c: Option<f64>,
    c_con: Option<f64>,
    model: u8,
) -> PyResult<Bound<'py, PyDict>> {
    let py = v0_cm_s.py();
    let m = build(material, phi_s, c, c_con, model)?;
    let sols: Mapped<_> = map(v0_cm_s, "v0_cm_s", |v| m.contact(v).map_err(errors::model))?;
    let d = PyDict::new(py);
    d.set_item("a_over_rp", sols.field(py, |s| s.a_over_rp)?)?;
    d.set_item("phi_e", sols.field(py, |s| s.phi_e)?)?;
    d.set_item("n_con_norm", sols.field(py, |s| s.n_con_norm)?)?;
    d.set_item("saturated", sols.field(py, |s| s.saturated)?)?;
    Ok(d)
}

/// v0 (cm/s) that makes a contact of a/r_p (paper Eq. 14; Eq. A4 for model 2). ValueError
/// beyond the domain (phi_e would reach phi_max).
#[pyfunction]
#[pyo3(signature = (material, phi_s, a_over_rp, *, c=None, c_con=None, model=1))]
fn v0_cm_s<'py>(
    material: &Bound<'py, PyAny>,
    phi_s: f64,
    a_over_rp: &Bound<'py, PyAny>,
    c: Option<f64>,
    c_con: Option<f64>,
    model: u8,
) -> PyResult<Bound<'py, PyAny>> {
    let m = build(material, phi_s, c, c_con, model)?;
    floats(a_over_rp, "a_over_rp", |x| m.v0_cm_s(x))
}

/// Filling factor of the compressed region phi_e(a/r_p) (paper Eq. 6; Eq. A3 for model 2),
/// for a/r_p in (0, 1]; values past phi_max come back as computed.
#[pyfunction]
#[pyo3(signature = (material, phi_s, a_over_rp, *, c=None, c_con=None, model=1))]
fn phi_e<'py>(
    material: &Bound<'py, PyAny>,
    phi_s: f64,
    a_over_rp: &Bound<'py, PyAny>,
    c: Option<f64>,
    c_con: Option<f64>,
    model: u8,
) -> PyResult<Bound<'py, PyAny>> {
    let m = build(material, phi_s, c, c_con, model)?;
    floats(a_over_rp, "a_over_rp", |x| m.phi_e(x))
}

/// N_con (r_p/r0)^-2 = C_con phi_e (a/r_p)^2 (paper Eq. 15 as on Fig. 6); with `r_p_cm`,
/// N_con itself for pebbles of that radius made of the material's monomers.
#[pyfunction]
#[pyo3(signature = (material, phi_s, a_over_rp, *, r_p_cm=None, c=None, c_con=None, model=1))]
#[allow(clippy::too_many_arguments)]
fn n_con<'py>(
    material: &Bound<'py, PyAny>,
    phi_s: f64,
    a_over_rp: &Bound<'py, PyAny>,
    r_p_cm: Option<f64>,
    c: Option<f64>,
    c_con: Option<f64>,
    model: u8,
) -> PyResult<Bound<'py, PyAny>> {
    let r0_cm = material_arg(material)?.r0_cm;
    let m = build(material, phi_s, c, c_con, model)?;
    match r_p_cm {
        Some(r_p) => floats(a_over_rp, "a_over_rp", |x| m.n_con(x, r_p, r0_cm)),
        None => floats(a_over_rp, "a_over_rp", |x| m.n_con_norm(x)),
    }
}

/// The low-velocity power law a/r_p = (v0/K)^(1/2) (corrected Appendix D,
/// docs/contact-model.md §4); `paper=True`: the paper's printed Eq. D4 (model 1 only).
#[pyfunction]
#[pyo3(signature = (material, phi_s, v0_cm_s, *, c=None, c_con=None, model=1, paper=false))]
#[allow(clippy::too_many_arguments)]
fn power_law_a_over_rp<'py>(
    material: &Bound<'py, PyAny>,
    phi_s: f64,
    v0_cm_s: &Bound<'py, PyAny>,
    c: Option<f64>,
    c_con: Option<f64>,
    model: u8,
    paper: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let m = build(material, phi_s, c, c_con, model)?;
    if paper {
        if m.model() != Model::One {
            return Err(PyValueError::new_err(
                "model = 2 is out of range: allowed 1 with paper=True (the paper's Eq. D4 is for model 1)",
            ));
        }
        floats(v0_cm_s, "v0_cm_s", |v| m.paper_power_law_a_over_rp(v))
    } else {
        floats(v0_cm_s, "v0_cm_s", |v| m.power_law_a_over_rp(v))
    }
}

/// Coefficient K (cm/s) of the small-a limit v0 = K (a/r_p)^2 (docs/contact-model.md §4).
#[pyfunction]
#[pyo3(signature = (material, phi_s, *, c=None, c_con=None, model=1))]
fn power_law_coefficient_cm_s(
    material: &Bound<'_, PyAny>,
    phi_s: f64,
    c: Option<f64>,
    c_con: Option<f64>,
    model: u8,
) -> PyResult<f64> {
    Ok(build(material, phi_s, c, c_con, model)?.power_law_coefficient_cm_s())
}

/// Where the model's domain ends: dict `kind` ('pebble_radius' or 'close_packing'),
/// `a_over_rp_max`, `v0_max_cm_s` (the largest v0 the inverse reaches; inf if none).
#[pyfunction]
#[pyo3(signature = (material, phi_s, *, c=None, c_con=None, model=1))]
fn saturation<'py>(
    material: &Bound<'py, PyAny>,
    phi_s: f64,
    c: Option<f64>,
    c_con: Option<f64>,
    model: u8,
) -> PyResult<Bound<'py, PyAny>> {
    let py = material.py();
    let s = build(material, phi_s, c, c_con, model)?.saturation();
    let d = PyDict::new(py);
    d.set_item("kind", to_py(py, &s.kind)?)?;
    d.set_item("a_over_rp_max", s.a_over_rp_max)?;
    d.set_item("v0_max_cm_s", s.v0_max_cm_s)?;
    Ok(d.into_any())
}

/// Fits C, C_con or C_2 (`what` = 'c', 'c-con', 'c2'; paper App. C, Eqs. C1-C2) to a data file
/// (CSV or JSON, schema in docs/contact-model.md), as `contact-model fit --json`: a dict with
/// `best`, `sigma2_min`, `curve` ([C, sigma^2] pairs), `n_points`, `n_skipped`, ... (and every
/// field the CLI's JSON gains). The selection keywords are the CLI's `--v0-min` etc.
#[pyfunction]
#[pyo3(signature = (data, what="c", *, c_min=None, c_max=None, points=200, c=C_DEFAULT,
    v0_min_cm_s=None, v0_max_cm_s=None, material=None, n_p_min=None, n_p_max=None, phi_s=None))]
#[allow(clippy::too_many_arguments)]
fn fit<'py>(
    py: Python<'py>,
    data: PathBuf,
    what: &str,
    c_min: Option<f64>,
    c_max: Option<f64>,
    points: usize,
    c: f64,
    v0_min_cm_s: Option<f64>,
    v0_max_cm_s: Option<f64>,
    material: Option<String>,
    n_p_min: Option<u64>,
    n_p_max: Option<u64>,
    phi_s: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let target = match what {
        "c" => FitTarget::C,
        "c-con" | "c_con" => FitTarget::CCon,
        "c2" => FitTarget::C2,
        other => {
            return Err(PyValueError::new_err(format!(
                "what = {other:?} is not a fit target: allowed 'c', 'c-con', 'c2'"
            )))
        }
    };
    // An unreadable file is an OSError; the crate reports every data problem as one kind.
    std::fs::File::open(&data)
        .and_then(|f| f.metadata())
        .and_then(|m| {
            if m.is_dir() {
                Err(std::io::Error::new(ErrorKind::IsADirectory, "is a folder"))
            } else {
                Ok(())
            }
        })
        .map_err(|e| {
            errors::os_error(
                e.kind(),
                format!("cannot read data file {}: {e}", data.display()),
            )
        })?;
    let mut opts = FitOptions::default_for(target);
    opts.c_min = c_min.unwrap_or(opts.c_min);
    opts.c_max = c_max.unwrap_or(opts.c_max);
    opts.curve_points = points;
    opts.c_for_phi_e = c;
    let selection = Selection {
        v0_min_cm_s,
        v0_max_cm_s,
        material,
        n_p_min,
        n_p_max,
        phi_s,
    };
    let res = contact_model::data::read_rows(&data)
        .and_then(|rows| contact_model::data::fit_points(&data, &rows, &selection))
        .and_then(|pts| match target {
            FitTarget::C => fit_c(&pts, &opts),
            FitTarget::CCon => fit_c_con(&pts, &opts),
            FitTarget::C2 => fit_c2(&pts, &opts),
        })
        .map_err(errors::model)?;
    to_py(py, &res)
}

/// Registers the functions and the constants PHI_MAX, C_DEFAULT, C_CON_DEFAULT, C2_DEFAULT.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(a_over_rp, m)?)?;
    m.add_function(wrap_pyfunction!(contact, m)?)?;
    m.add_function(wrap_pyfunction!(v0_cm_s, m)?)?;
    m.add_function(wrap_pyfunction!(phi_e, m)?)?;
    m.add_function(wrap_pyfunction!(n_con, m)?)?;
    m.add_function(wrap_pyfunction!(power_law_a_over_rp, m)?)?;
    m.add_function(wrap_pyfunction!(power_law_coefficient_cm_s, m)?)?;
    m.add_function(wrap_pyfunction!(saturation, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add("PHI_MAX", PHI_MAX)?;
    m.add("C_DEFAULT", C_DEFAULT)?;
    m.add("C_CON_DEFAULT", C_CON_DEFAULT)?;
    m.add("C2_DEFAULT", C2_DEFAULT)?;
    Ok(())
}
