//! The one place that talks to the contact model (crate `contact-model`, paper Section 3).
//!
//! Everything the inversion needs from the contact-surface model goes through this module:
//! v0(a/r_p) at phi_s = phi_p (paper Eqs. 6 and 14), the static compressive strength P_comp(phi)
//! (paper Eq. 5) and phi_max. Adapting to a change of the `contact-model` API is a change here
//! only.

use contact_model::{ContactModel, ModelError};
use jkr_contact::Material;

use crate::error::CometError;

/// Closest-packing filling factor phi_max = sqrt(2) pi / 6 (paper Eq. 5).
pub(crate) const PHI_MAX: f64 = contact_model::PHI_MAX;

fn model_error(e: ModelError) -> CometError {
    CometError::ContactModel(e.to_string())
}

/// The contact model of one pebble composition at one initial filling factor phi_s.
#[derive(Debug, Clone)]
pub(crate) struct PebbleContact {
    model: ContactModel,
}

impl PebbleContact {
    /// The model for monomers `material` (E_roll and m0 come from it) at phi_s; `c = None`
    /// keeps the contact model's fiducial C (paper: 1.5).
    pub(crate) fn new(material: &Material, phi_s: f64, c: Option<f64>) -> Result<Self, CometError> {
        let model = ContactModel::new(material, phi_s).map_err(model_error)?;
        let model = match c {
            Some(c) => model.with_c(c).map_err(model_error)?,
            None => model,
        };
        Ok(Self { model })
    }

    /// Collision velocity v0 (cm/s) that makes a contact of radius a/r_p (paper Eq. 14).
    pub(crate) fn v0_cm_s(&self, a_over_rp: f64) -> Result<f64, CometError> {
        self.model.v0_cm_s(a_over_rp).map_err(model_error)
    }
}

/// Static compressive strength P_comp(phi) (dyn cm^-2) of aggregates of `material` monomers
/// (paper Eq. 5).
pub(crate) fn compressive_strength_dyn_cm2(
    material: &Material,
    phi: f64,
) -> Result<f64, CometError> {
    contact_model::compressive_strength_dyn_cm2(material, phi).map_err(model_error)
}
