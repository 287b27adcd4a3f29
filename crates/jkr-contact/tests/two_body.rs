//! Two-monomer dynamics on the engine: sticking threshold, rebound speed, ledger, extremes.

use jkr_contact::two_body::{run_pair_collision, Outcome, PairCollision};
use jkr_contact::Material;

#[test]
fn smoke_head_on() {
    let ice = Material::ice();
    for v in [100.0, 500.0, 590.0, 600.0, 700.0, 2000.0] {
        let r = run_pair_collision(&ice, PairCollision::head_on(v)).unwrap();
        eprintln!(
            "v {v} {:?} after {} err {:e} steps {}",
            r.outcome, r.v_rel_after_cm_s, r.relative_energy_error, r.steps
        );
    }
    let _ = Outcome::Stick;
}
