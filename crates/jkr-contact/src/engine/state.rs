//! The engine's dynamical state, handed over by value: what [`Engine::new`] starts from and
//! [`Engine::state`] exports (docs/architecture.md, docs/formats.md "Engine state file").

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::{ContactRecord, Engine, EngineConfig, EngineError};
use crate::Material;

/// Monomer positions, velocities and spins with the contacts and their history: everything
/// the engine needs to continue a run exactly, besides the material and the configuration.
/// CGS units; one entry per monomer in each array, in the same order.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct State {
    /// Monomer centres (cm). In a periodic box the engine keeps them in [0, L).
    pub positions_cm: Vec<DVec3>,
    /// Monomer velocities (cm/s).
    pub velocities_cm_s: Vec<DVec3>,
    /// Monomer angular velocities (rad/s).
    pub angular_velocities_rad_s: Vec<DVec3>,
    /// Contacts with their full history (pointers, twist, periodic image shift); absent in a
    /// file means none (touching pairs then become fresh contacts in [`Engine::new`]).
    #[serde(default)]
    pub contacts: Vec<ContactRecord>,
}

impl State {
    /// Monomers at `positions_cm`, at rest, without contacts.
    pub fn at_rest(positions_cm: Vec<DVec3>) -> Self {
        let n = positions_cm.len();
        Self::moving(positions_cm, vec![DVec3::ZERO; n])
    }

    /// Monomers at `positions_cm` moving with `velocities_cm_s`, without spin or contacts.
    pub fn moving(positions_cm: Vec<DVec3>, velocities_cm_s: Vec<DVec3>) -> Self {
        let n = positions_cm.len();
        Self {
            positions_cm,
            velocities_cm_s,
            angular_velocities_rad_s: vec![DVec3::ZERO; n],
            contacts: Vec::new(),
        }
    }

    /// Number of monomers.
    pub fn len(&self) -> usize {
        self.positions_cm.len()
    }

    /// True without monomers.
    pub fn is_empty(&self) -> bool {
        self.positions_cm.is_empty()
    }
}

/// The engine state file (docs/formats.md "Engine state file"): what `collision-sim run
/// --write-scene` writes and `jkr-contact bench --state` / `compare --state` read. One flat
/// JSON object; keys other than these are ignored on reading, so an aggregate file is one too.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateFile {
    /// The monomer material.
    pub material: Material,
    /// Positions, velocities, spins and contacts, as top-level keys of the file.
    #[serde(flatten)]
    pub state: State,
    /// Periodic box side (cm), `None` (absent or `null`) for open space.
    #[serde(default)]
    pub box_side_cm: Option<f64>,
}

impl Engine {
    /// Builds an engine for identical monomers of `material` from `state`.
    ///
    /// `state.contacts` carries existing contacts with their history; pairs that touch
    /// (delta >= 0) but are not listed become fresh contacts. Periodic positions outside
    /// [0, L) are wrapped (with the contacts' shifts adjusted).
    pub fn new(
        material: &Material,
        state: State,
        config: EngineConfig,
    ) -> Result<Self, EngineError> {
        let State {
            positions_cm,
            velocities_cm_s,
            angular_velocities_rad_s,
            contacts,
        } = state;
        Self::from_parts(
            material,
            positions_cm,
            velocities_cm_s,
            angular_velocities_rad_s,
            contacts,
            config,
        )
    }

    /// A copy of the current state: positions, velocities, spins and [`Engine::contacts`].
    pub fn state(&self) -> State {
        State {
            positions_cm: self.particles.pos.clone(),
            velocities_cm_s: self.particles.vel.clone(),
            angular_velocities_rad_s: self.particles.omega.clone(),
            contacts: self.contacts(),
        }
    }

    /// The current state, consuming the engine (no copy of the monomer arrays).
    pub fn into_state(self) -> State {
        let contacts = self.contacts();
        State {
            positions_cm: self.particles.pos,
            velocities_cm_s: self.particles.vel,
            angular_velocities_rad_s: self.particles.omega,
            contacts,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The state file is flat, in the order material, positions, velocities, spins, contacts,
    /// box side; reading ignores other keys (an aggregate file is a state file) and takes
    /// absent contacts and box side as none.
    #[test]
    fn state_file_layout_and_lenient_reading() {
        let f = StateFile {
            material: Material::ice(),
            state: State {
                contacts: vec![ContactRecord::fresh(0, 1, [0, 0, 0], DVec3::X)],
                ..State::at_rest(vec![DVec3::ZERO, DVec3::X])
            },
            box_side_cm: None,
        };
        let text = serde_json::to_string(&f).unwrap();
        let keys = [
            "\"material\"",
            "\"positions_cm\"",
            "\"velocities_cm_s\"",
            "\"angular_velocities_rad_s\"",
            "\"contacts\"",
            "\"box_side_cm\"",
        ];
        let at: Vec<usize> = keys.iter().map(|k| text.find(k).unwrap()).collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{text}");
        assert_eq!(serde_json::from_str::<StateFile>(&text).unwrap(), f);
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let o = v.as_object_mut().unwrap();
        o.remove("contacts");
        o.remove("box_side_cm");
        o.insert("format_version".into(), 1.into());
        let back: StateFile = serde_json::from_value(v).unwrap();
        assert!(back.state.contacts.is_empty() && back.box_side_cm.is_none());
        assert_eq!(back.state.positions_cm, f.state.positions_cm);
    }

    /// `state()` and `into_state()` export what `new` was given (two touching monomers at
    /// rest: the fresh contact appears in the export).
    #[test]
    fn state_round_trips_through_the_engine() {
        let m = Material::ice();
        let c = m.constants().unwrap();
        let d = 2.0 * c.r0_cm - c.delta_0_cm;
        let s = State::at_rest(vec![DVec3::ZERO, DVec3::new(d, 0.0, 0.0)]);
        let config = EngineConfig::with_default_dt(&c, 0.0, super::super::Boundary::Open);
        let e = Engine::new(&m, s.clone(), config).unwrap();
        let out = e.state();
        assert_eq!(out.positions_cm, s.positions_cm);
        assert_eq!(out.contacts.len(), 1);
        assert_eq!(e.into_state(), out);
    }
}
