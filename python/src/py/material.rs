//! `pebble_contact.Material`: a monomer material (paper Table 1) and its derived constants.

use std::path::PathBuf;

use jkr_contact::Material;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use super::convert::{py_to_json, to_py};
use super::errors;

/// A monomer material, CGS units (paper Table 1): `Material.ice()`, `Material.silicate()`,
/// `Material.from_dict({...})` with the material JSON keys, `Material.from_json(path)`, or
/// `Material(spec)` with a name, a path or a dict.
#[pyclass(name = "Material", module = "pebble_contact", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PyMaterial {
    pub(crate) inner: Material,
}

/// A material from a `Material`, a preset name or JSON path (str or os.PathLike), or a dict of
/// the material JSON keys (`name`, `r0_cm`, `density_g_cm3`, `surface_energy_erg_cm2`,
/// `poisson_ratio`, `young_modulus_dyn_cm2`, `xi_crit_cm`).
pub(crate) fn material_arg(x: &Bound<'_, PyAny>) -> PyResult<Material> {
    if let Ok(m) = x.cast::<PyMaterial>() {
        return Ok(m.get().inner.clone());
    }
    if let Ok(s) = x.cast::<PyString>() {
        return Material::from_name_or_file(&s.to_cow()?).map_err(errors::material);
    }
    if x.cast::<PyDict>().is_ok() {
        let value = py_to_json(x, "material")?;
        let m: Material = serde_json::from_value(value)
            .map_err(|e| PyValueError::new_err(format!("material dict: {e}")))?;
        m.validate().map_err(errors::material)?;
        return Ok(m);
    }
    if let Ok(p) = x.extract::<PathBuf>() {
        return Material::from_json_file(&p).map_err(errors::material);
    }
    Err(PyTypeError::new_err(format!(
        "material: expected a Material, 'ice', 'silicate', a material JSON path or a dict, got {}",
        x.get_type().name()?
    )))
}

#[pymethods]
impl PyMaterial {
    /// `Material('ice')`, `Material('my.json')` or `Material({...})` (see `material_arg`).
    #[new]
    fn new(spec: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self {
            inner: material_arg(spec)?,
        })
    }

    /// Ice, paper Table 1: r0 = 0.1 um, 1.0 g/cm^3, gamma = 100 mJ/m^2, nu = 0.25, E = 7 GPa,
    /// xi_crit = 8 Angstrom.
    #[staticmethod]
    fn ice() -> Self {
        Self {
            inner: Material::ice(),
        }
    }

    /// Silicate, paper Table 1: r0 = 0.1 um, 2.65 g/cm^3, gamma = 20 mJ/m^2, nu = 0.17,
    /// E = 54 GPa, xi_crit = 20 Angstrom.
    #[staticmethod]
    fn silicate() -> Self {
        Self {
            inner: Material::silicate(),
        }
    }

    /// From a dict with the material JSON keys (all seven; unknown keys are an error).
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        Ok(Self {
            inner: material_arg(d.as_any())?,
        })
    }

    /// From a material JSON file (docs/formats.md); OSError when it cannot be read.
    #[staticmethod]
    fn from_json(path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: Material::from_json_file(&path).map_err(errors::material)?,
        })
    }

    /// The seven parameters as a dict (the material JSON form).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner)
    }

    /// Every derived constant (dict, CGS, unit in each key: `v_stick_cm_s`, `t_c_s`, `e_roll_erg`,
    /// `f_c_dyn`, ...), as `jkr-contact constants --json` prints them.
    fn constants<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let c = self.inner.constants().map_err(errors::material)?;
        to_py(py, &c)
    }

    /// Name used in outputs.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }
    /// Monomer radius r0 (cm).
    #[getter]
    fn r0_cm(&self) -> f64 {
        self.inner.r0_cm
    }
    /// Material density rho0 (g/cm^3).
    #[getter]
    fn density_g_cm3(&self) -> f64 {
        self.inner.density_g_cm3
    }
    /// Surface energy gamma (erg/cm^2 = mJ/m^2).
    #[getter]
    fn surface_energy_erg_cm2(&self) -> f64 {
        self.inner.surface_energy_erg_cm2
    }
    /// Poisson's ratio nu.
    #[getter]
    fn poisson_ratio(&self) -> f64 {
        self.inner.poisson_ratio
    }
    /// Young's modulus E (dyn/cm^2).
    #[getter]
    fn young_modulus_dyn_cm2(&self) -> f64 {
        self.inner.young_modulus_dyn_cm2
    }
    /// Critical rolling displacement xi_crit (cm).
    #[getter]
    fn xi_crit_cm(&self) -> f64 {
        self.inner.xi_crit_cm
    }
    /// Monomer mass m0 = (4/3) pi r0^3 rho0 (g).
    #[getter]
    fn monomer_mass_g(&self) -> f64 {
        self.inner.monomer_mass_g()
    }
    /// Rolling energy E_roll = 6 pi^2 gamma r0 xi_crit (erg), paper Eq. 1.
    #[getter]
    fn rolling_energy_erg(&self) -> f64 {
        self.inner.rolling_energy_erg()
    }

    fn __repr__(&self) -> String {
        let m = &self.inner;
        format!(
            "Material(name={:?}, r0_cm={:?}, density_g_cm3={:?}, surface_energy_erg_cm2={:?}, \
             poisson_ratio={:?}, young_modulus_dyn_cm2={:?}, xi_crit_cm={:?})",
            m.name,
            m.r0_cm,
            m.density_g_cm3,
            m.surface_energy_erg_cm2,
            m.poisson_ratio,
            m.young_modulus_dyn_cm2,
            m.xi_crit_cm
        )
    }
}
