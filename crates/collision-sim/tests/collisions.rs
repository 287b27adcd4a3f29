//! Collisions on the real engine with small test pebbles: conservation, determinism across
//! rayon thread counts and a smoke grid in v0. Heavier checks are `#[ignore]`d; run them with
//! `cargo test -p collision-sim --release --test collisions -- --ignored`.

use aggregate_gen::Aggregate;
use collision_sim::{CollisionOutput, CollisionParams, CollisionRun, StopRule};

/// [`jkr_contact::synthetic::compact_pebble`] as an open ice aggregate.
fn compact_pebble(n: usize, seed: u64) -> Aggregate {
    let state = jkr_contact::synthetic::compact_pebble(n, seed);
    Aggregate::from_state(jkr_contact::Material::ice(), state, None)
}

/// [`jkr_contact::synthetic::lattice_pebble`] as an open ice aggregate.
fn lattice_pebble(radius_r0: f64, keep: f64, seed: u64) -> Aggregate {
    let state = jkr_contact::synthetic::lattice_pebble(radius_r0, keep, seed);
    Aggregate::from_state(jkr_contact::Material::ice(), state, None)
}

fn collide(n: usize, v0: f64, seed: u64, stop: StopRule) -> CollisionOutput {
    let p = compact_pebble(n, 42);
    let mut params = CollisionParams::new(v0);
    params.seed = seed;
    params.stop = stop;
    CollisionRun::new(&p, params).unwrap().run(|_| {}).unwrap()
}

/// Total momentum stays zero to rounding (pair forces are antisymmetric; tolerance 1e-10 of one
/// pebble's momentum), and with k_n = 0 the energy ledger balances (kinetic + stored +
/// dissipated constant to 1e-3 of the ledger scale).
#[test]
fn momentum_and_energy_are_conserved() {
    let stop = StopRule {
        max_steps: 20_000,
        ..StopRule::default()
    };
    let out = collide(120, 300.0, 1, stop);
    let r = &out.result;
    eprintln!(
        "conservation: {} steps, momentum error {:e}, energy error {:e}, {}",
        r.steps, r.momentum_error, r.energy_error, r.outcome
    );
    assert!(
        out.connections.iter().any(|s| s.n_cross_contacts > 0),
        "never touched"
    );
    assert!(
        r.momentum_error < 1e-10,
        "momentum error {:e}",
        r.momentum_error
    );
    assert!(r.energy_error < 1e-3, "energy error {:e}", r.energy_error);
}

/// Same bits with 1 and 2 rayon threads (the pebbles are big enough, 2 x 1100 monomers, for
/// the engine's parallel paths to engage).
#[test]
fn same_bits_for_one_and_two_threads() {
    let stop = StopRule {
        max_steps: 1_500,
        ..StopRule::default()
    };
    let p = compact_pebble(1100, 5);
    let run_in = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut params = CollisionParams::new(2000.0);
            params.stop = stop.clone();
            params.gap_over_r0 = 0.01;
            CollisionRun::new(&p, params).unwrap().run(|_| {}).unwrap()
        })
    };
    let (one, two) = (run_in(1), run_in(2));
    assert_eq!(one.result.inputs.threads, 1);
    assert_eq!(two.result.inputs.threads, 2);
    assert_eq!(one.result.state_fingerprint, two.result.state_fingerprint);
    assert_eq!(one.connections, two.connections);
}

/// Smoke grid: a/r_p grows with v0, and the number of connections increases for ice at a
/// moderate v0 (paper Fig. 5, docs/physics.md §6.2).
#[test]
fn smoke_grid_a_over_rp_grows_with_v0() {
    let stop = StopRule {
        max_steps: 60_000,
        settle_window_tc: 100.0,
        ..StopRule::default()
    };
    // ~200 monomers, filling factor ~0.22, r_p ~ 8 r0.
    let p = lattice_pebble(10.0, 0.3, 7);
    let mut last = 0.0;
    for v0 in [250.0, 1000.0, 4000.0] {
        let mut params = CollisionParams::new(v0);
        params.seed = 3;
        params.stop = stop.clone();
        let out = CollisionRun::new(&p, params).unwrap().run(|_| {}).unwrap();
        let r = &out.result;
        eprintln!(
            "N_p = {} v0 = {v0}: {} {:?} steps {} a/r_p = {:.4} N_con = {} connections {} -> {}",
            p.monomers(),
            r.outcome,
            r.stop_reason,
            r.steps,
            r.measurements.a_over_rp,
            r.measurements.n_con,
            r.n_connections_initial,
            r.n_connections_final
        );
        assert!(
            r.measurements.a_over_rp > last,
            "a/r_p did not grow at v0 = {v0}"
        );
        last = r.measurements.a_over_rp;
        assert_eq!(r.outcome, collision_sim::Outcome::Stick);
        assert!(
            r.momentum_error < 1e-10,
            "momentum error {:e}",
            r.momentum_error
        );
        // The ledger error grows with v0 at fixed dt (about first order in dt, see
        // docs/validation.md); 0.1 is a sanity bound, not the accuracy target.
        assert!(r.energy_error < 0.1, "energy error {:e}", r.energy_error);
        if v0 == 1000.0 {
            assert!(r.n_connections_final > r.n_connections_initial);
        }
    }
}
