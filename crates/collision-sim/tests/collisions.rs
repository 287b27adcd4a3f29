//! Collisions on the real engine with small test pebbles: conservation, determinism across
//! rayon thread counts, a bounce, a fragmentation and a smoke grid in v0. Heavier checks are `#[ignore]`d; run them with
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

/// Smoke grid: a/r_p grows with v0 and follows the paper's model within the lattice pebbles'
/// measured scatter, and the number of connections increases for ice at a moderate v0
/// (paper Fig. 5, docs/physics.md §6.2).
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
            "N_p = {} v0 = {v0}: {} {:?} steps {} a/r_p = {:.4} N_con = {} connections {} -> {} energy error {:.2e}",
            p.monomers(),
            r.outcome,
            r.stop_reason,
            r.steps,
            r.measurements.a_over_rp,
            r.measurements.n_con,
            r.n_connections_initial,
            r.n_connections_final,
            r.energy_error
        );
        let model = contact_model::ContactModel::new(&jkr_contact::Material::ice(), r.phi_from_rp)
            .unwrap()
            .a_over_rp(v0)
            .unwrap();
        let ratio = r.measurements.a_over_rp / model;
        eprintln!(
            "  phi_from_rp {:.4} model a/r_p {model:.4} ratio {ratio:.4}",
            r.phi_from_rp
        );
        // Against the paper's model (C = 1.5) at the pebble's phi: with N_con >= 8 the lattice
        // pebbles land 0-20 % above it (docs/validation.md, collision-sim; measured here 1.19
        // and 1.13 at 1000 and 4000 cm/s), plus the Monte Carlo error 0.29/sqrt(N_con) (Eq.
        // B1); with fewer points a is set by where they sit (measured 1.63 at 250 cm/s).
        if r.measurements.n_con >= 8 {
            assert!(
                (0.9..1.3).contains(&ratio),
                "a/r_p / model = {ratio} at v0 = {v0}"
            );
        } else {
            assert!(
                (0.5..2.0).contains(&ratio),
                "a/r_p / model = {ratio} at v0 = {v0}"
            );
        }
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
        // docs/validation.md); measured 4.1e-6, 1.6e-5, 6.6e-4 at 250, 1000, 4000 cm/s.
        assert!(r.energy_error < 5e-3, "energy error {:e}", r.energy_error);
        if v0 == 1000.0 {
            assert!(r.n_connections_final > r.n_connections_initial);
        }
    }
}

/// The initial and final ledgers of a run (erg), from `energy_ledger`.
fn ledgers(
    r: &collision_sim::CollisionResult,
) -> (jkr_contact::EnergyLedger, jkr_contact::EnergyLedger) {
    let get = |k: &str| serde_json::from_value(r.energy_ledger[k].clone()).unwrap();
    (get("initial"), get("final"))
}

/// A bounce on the real engine: two close-packed (FCC, phi ~ 0.74, 177 monomers, r_p ~ 5 r0)
/// ice pebbles at 10 m/s come apart as the two pebbles they were (shares 1/2 and 1/2, two
/// bodies), receding at a speed between 0 and v0 (an inelastic bounce: measured v_sep = 269
/// cm/s, restitution 0.27), the kinetic energy lost is dissipated, momentum is conserved.
#[test]
fn close_packed_pebbles_bounce_slower_than_they_came() {
    let p = lattice_pebble(6.0, 1.0, 7);
    let v0 = 1000.0;
    let mut params = CollisionParams::new(v0);
    params.seed = 3;
    params.stop = StopRule {
        max_steps: 20_000,
        ..StopRule::default()
    };
    let out = CollisionRun::new(&p, params).unwrap().run(|_| {}).unwrap();
    let r = &out.result;
    assert_eq!(
        r.outcome,
        collision_sim::Outcome::Bounce,
        "{:?}",
        r.outcome_detail
    );
    assert_eq!(r.stop_reason, collision_sim::StopReason::Separated);
    assert!(
        out.connections.iter().any(|s| s.n_cross_contacts > 0),
        "never touched"
    );
    // Each pebble whole: exactly half of the monomers in each of the two bodies.
    assert_eq!(r.outcome_detail.n_fragments, 2);
    assert_eq!(r.outcome_detail.largest_fragment_share, 0.5);
    assert_eq!(r.outcome_detail.second_fragment_share, 0.5);
    let v_sep = out.connections.last().unwrap().v_sep_cm_s;
    assert!(
        v_sep > 0.05 * v0 && v_sep < v0,
        "v_sep = {v_sep} cm/s, v0 = {v0}"
    );
    // Energy: the kinetic energy fell by more than the part still in the rebound, and the
    // ledger balances it with dissipation (energy_error, measured 1.7e-5).
    let (l0, l) = ledgers(r);
    // Rebound kinetic energy of the two pebbles (mass N_p m0 each, +-v_sep/2 in the centre-of-
    // mass frame): N_p m0 v_sep^2 / 4, against N_p m0 v0^2 / 4 at the start.
    let m0_g = jkr_contact::Material::ice().constants().unwrap().m0_g;
    let e_rebound = 0.25 * p.monomers() as f64 * m0_g * v_sep * v_sep;
    assert!(l.kinetic_erg() < l0.kinetic_erg());
    assert!(l.dissipated_erg() > 0.0);
    assert!(
        e_rebound < l0.kinetic_erg(),
        "{e_rebound:e} vs {:e}",
        l0.kinetic_erg()
    );
    assert!(r.energy_error < 1e-4, "energy error {:e}", r.energy_error);
    assert!(
        r.momentum_error < 1e-10,
        "momentum error {:e}",
        r.momentum_error
    );
}

/// A fragmentation on the real engine: two loose (phi ~ 0.22, 96 monomers each) ice pebbles
/// at 100 m/s shatter: the largest body holds at most half the monomers (measured 2 %, 167
/// bodies of 192 monomers), the bodies' shares add up to the whole (n_fragments x the largest
/// share >= 1, and at most one body per monomer), contacts broke, momentum is conserved.
#[test]
fn loose_pebbles_shatter_at_high_speed() {
    let p = lattice_pebble(8.0, 0.3, 7);
    let n = 2 * p.monomers();
    let mut params = CollisionParams::new(10_000.0);
    params.seed = 3;
    params.stop = StopRule {
        max_steps: 40_000,
        ..StopRule::default()
    };
    let out = CollisionRun::new(&p, params).unwrap().run(|_| {}).unwrap();
    let r = &out.result;
    let d = &r.outcome_detail;
    assert_eq!(r.outcome, collision_sim::Outcome::Fragment, "{d:?}");
    assert_ne!(r.stop_reason, collision_sim::StopReason::StepCap);
    assert!(d.largest_fragment_share <= 0.5 && d.second_fragment_share <= d.largest_fragment_share);
    // Mass sum: n bodies of at most the largest share hold all monomers; shares are whole
    // monomers (k / n for integer k).
    assert!(
        d.n_fragments as f64 * d.largest_fragment_share >= 1.0 - 1e-12,
        "{d:?}"
    );
    assert!(d.n_fragments <= n);
    let k = d.largest_fragment_share * n as f64;
    assert!((k - k.round()).abs() < 1e-9, "{d:?}");
    // Shattered, not merely split: more than a quarter as many bodies as monomers.
    assert!(d.n_fragments > n / 4, "{d:?}");
    let (_, l) = ledgers(r);
    assert!(l.dissipated_breaking_erg > 0.0);
    assert!(r.n_connections_final < r.n_connections_initial / 2);
    assert!(r.energy_error < 2e-2, "energy error {:e}", r.energy_error);
    assert!(
        r.momentum_error < 1e-10,
        "momentum error {:e}",
        r.momentum_error
    );
}
