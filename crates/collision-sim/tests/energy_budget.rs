//! The energy budget of a small collision on the real engine: the impact energy is 1/2 mu v0^2,
//! every dissipation channel is non-negative, and the parts sum to the impact energy within the
//! ledger's error (docs/collisions.md, "Energy budget").

use aggregate_gen::Aggregate;
use collision_sim::{CollisionParams, CollisionRun, StopRule};

#[test]
fn parts_sum_to_the_impact_energy_within_the_ledger_error() {
    let state = jkr_contact::synthetic::compact_pebble(120, 42);
    let p = Aggregate::from_state(jkr_contact::Material::ice(), state, None);
    let n = p.monomers();
    let m0_g = p.material.monomer_mass_g();
    let v0 = 300.0;
    let mut params = CollisionParams::new(v0);
    params.seed = 1;
    params.stop = StopRule {
        max_steps: 20_000,
        ..StopRule::default()
    };
    let out = CollisionRun::new(&p, params).unwrap().run(|_| {}).unwrap();
    let r = &out.result;
    let b = r.energy_budget.expect("the engine's runs carry a budget");
    let f = &b.parts_fraction;
    eprintln!("{} steps, {}, budget {b:#?}", r.steps, r.outcome);

    // Two equal pebbles of n monomers: mu = m0 n / 2, impact = m0 n v0^2 / 4 (rounding only).
    let impact = m0_g * n as f64 * v0 * v0 / 4.0;
    assert!(
        (b.impact_kinetic_erg / impact - 1.0).abs() < 1e-12,
        "{} vs {impact}",
        b.impact_kinetic_erg
    );
    // The synthetic pebble starts at rest: no internal kinetic energy beyond rounding.
    assert!(
        b.initial_internal_kinetic_erg.abs() < 1e-12 * impact,
        "{b:?}"
    );
    // Friction and breaking only take energy out; k_n = 0 means no damping at all.
    for (name, x) in [
        ("rolling", f.dissipated_rolling),
        ("sliding", f.dissipated_sliding),
        ("twisting", f.dissipated_twisting),
        ("breaking", f.dissipated_breaking),
    ] {
        assert!(x >= 0.0, "{name} dissipation {x} < 0");
    }
    assert_eq!(f.dissipated_damping, 0.0);
    assert!(
        f.dissipated_rolling > 0.0,
        "the pebbles touched: rolling must dissipate"
    );
    // Closure. The budget's closure error is the ledger's change of its conserved total, so it
    // must equal energy_error x ledger scale (the same number computed two ways; 1e-9 of the
    // impact energy for the different summation order). The parts must sum to the impact
    // energy within 5e-3 of it: 30x the closure this run has (1.5e-4, the ledger's error at
    // dt = 0.1 t_c), and below every non-zero part here (the smallest, the final bulk kinetic
    // energy, is 1.7e-2), so a channel left out of the budget fails the test.
    let l = &r.energy_ledger;
    let scale = |k: &str| {
        let v: jkr_contact::EnergyLedger = serde_json::from_value(l[k].clone()).unwrap();
        v.scale_erg()
    };
    let ledger_erg = r.energy_error * scale("initial").max(scale("final"));
    assert!(
        (b.closure_error_erg.abs() - ledger_erg).abs() <= 1e-9 * impact,
        "closure {:e} erg vs ledger {ledger_erg:e} erg",
        b.closure_error_erg
    );
    assert!((f.sum() - 1.0).abs() < 5e-3, "parts sum to {}", f.sum());
    assert!((b.closure_error_fraction - (f.sum() - 1.0)).abs() < 1e-12);
}
