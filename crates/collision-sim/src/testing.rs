//! Test helpers shared by the unit tests, the integration tests and the sweep's smoke tests.
//! Not part of the stable API.

use aggregate_gen::{Aggregate, ContactRecord};
use glam::DVec3;
use jkr_contact::Material;
use rand::RngExt;
use rand_pcg::Pcg64;

/// A compact random pebble built by sequential random contact: each new monomer touches a
/// random existing one (biased to the centre) in a random direction, at the JKR equilibrium
/// spacing, and is kept only if it is clear of every other monomer. Contacts are fresh
/// records, so the pebble is one connected tree (test pebbles only).
pub fn compact_pebble(n: usize, seed: u64) -> Aggregate {
    let m = Material::ice();
    let r0 = m.r0_cm;
    let delta0 = m.constants().unwrap().delta_0_cm;
    let mut rng = Pcg64::new(seed as u128, 0xc011_1510);
    let mut pos = vec![DVec3::ZERO];
    let mut contacts = Vec::new();
    while pos.len() < n {
        let k = rng.random_range(0..pos.len());
        // Prefer monomers near the centre, so the cluster stays compact.
        let k2 = rng.random_range(0..pos.len());
        let k = if pos[k2].length() < pos[k].length() {
            k2
        } else {
            k
        };
        let dir = loop {
            let v = DVec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - DVec3::ONE;
            let l = v.length();
            if l > 1e-3 && l <= 1.0 {
                break v / l;
            }
        };
        // Equilibrium spacing 2 r0 - delta_0, so the test pebble starts near rest.
        let x = pos[k] + (2.0 * r0 - delta0) * dir;
        if pos
            .iter()
            .enumerate()
            .any(|(q, p)| q != k && p.distance(x) < 2.0 * r0 * 1.01)
        {
            continue;
        }
        let j = pos.len();
        contacts.push(ContactRecord::fresh(k, j, [0, 0, 0], dir));
        pos.push(x);
    }
    let mut agg = Aggregate::at_rest(m, pos);
    agg.contacts = contacts;
    agg
}
