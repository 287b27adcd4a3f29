//! Restart: exporting `Engine::state()` (through a JSON round trip, as a file would) and
//! building a new engine from it continues the run bit-identically: positions, velocities,
//! spins, contact records (pointers and twist, which carry the contacts' irreversible
//! rolling, sliding and twisting displacements, docs/physics.md §1.3) and the ledger's
//! kinetic and stored energy. Undamped and damped, open and in a shrinking periodic box with
//! either box motion.
//!
//! Exact equality is the expected value: the state holds everything the step reads besides
//! the material and the configuration (docs/architecture.md). The dissipated and boundary-work
//! totals restart from zero in the new engine, so their increments since the restart are
//! compared instead, to 1e-12 of the ledger scale (sums of the same terms started from
//! different values differ by rounding only).
//!
//! All with k_n = 0, the engine's documented restart contract: with damping, an engine's
//! first force after construction uses v rather than v(t - dt/2), so a continued engine and a
//! rebuilt one differ from the first step on. Damped runs are made restartable by rebuilding
//! at every segment boundary (aggregate-gen `sim.rs`); their damped shrinking-box restarts
//! are checked on the whole state in `crates/aggregate-gen/tests/compress_carve.rs`.

use glam::DVec3;
use jkr_contact::engine::BoxMotion;
use jkr_contact::synthetic::{lattice_gas, random_aggregate};
use jkr_contact::{Boundary, EnergyLedger, Engine, EngineConfig, Material, State};
use rand::{RngExt, SeedableRng};

fn spins(n: usize, seed: u64, w_rad_s: f64) -> Vec<DVec3> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ) * w_rad_s
        })
        .collect()
}

/// A spinning undamped random ice cluster of `n` monomers in open space.
fn open_cluster(n: usize, v_cm_s: f64) -> Engine {
    let m = Material::ice();
    let c = m.constants().unwrap();
    let (pos, vel) = random_aggregate(&m, n, 5, 0.3, v_cm_s).unwrap();
    let w = spins(n, 6, v_cm_s / c.r0_cm);
    let state = State {
        positions_cm: pos,
        velocities_cm_s: vel,
        angular_velocities_rad_s: w,
        contacts: vec![],
    };
    Engine::new(
        &m,
        state,
        EngineConfig::with_default_dt(&c, 0.0, Boundary::Open),
    )
    .unwrap()
}

/// An undamped silicate lattice gas (12^3, 100 cm/s per component) in a periodic box
/// shrinking at `rate_cm_s` with `motion`.
fn periodic_gas(rate_cm_s: f64, motion: BoxMotion) -> Engine {
    let m = Material::silicate();
    let c = m.constants().unwrap();
    let (pos, vel, l) = lattice_gas(&m, 12, 3, 100.0).unwrap();
    let n = pos.len();
    let state = State {
        positions_cm: pos,
        velocities_cm_s: vel,
        angular_velocities_rad_s: spins(n, 9, 100.0 / c.r0_cm),
        contacts: vec![],
    };
    let cfg = EngineConfig::with_default_dt(&c, 0.0, Boundary::Periodic { side_cm: l });
    let mut e = Engine::new(&m, state, cfg).unwrap();
    e.set_box_motion(motion).unwrap();
    e.set_box_side(l, rate_cm_s).unwrap();
    e
}

/// A new engine from `a`'s exported state (JSON round trip), configuration, box side, rate
/// and motion: what a checkpoint file and its reader hand over.
fn restarted(a: &Engine) -> Engine {
    let json = serde_json::to_string(&a.state()).unwrap();
    let state: State = serde_json::from_str(&json).unwrap();
    let mut cfg = a.config();
    if let Some(side_cm) = a.box_side_cm() {
        cfg.boundary = Boundary::Periodic { side_cm };
    }
    let mut b = Engine::new(a.material(), state, cfg).unwrap();
    if let Some(side_cm) = a.box_side_cm() {
        b.set_box_motion(a.box_motion()).unwrap();
        b.set_box_side(side_cm, a.box_rate_cm_s()).unwrap();
    }
    b
}

/// The dissipated and boundary-work terms of `l` minus those of `l0`.
fn increments(l: &EnergyLedger, l0: &EnergyLedger) -> [f64; 6] {
    [
        l.dissipated_rolling_erg - l0.dissipated_rolling_erg,
        l.dissipated_sliding_erg - l0.dissipated_sliding_erg,
        l.dissipated_twisting_erg - l0.dissipated_twisting_erg,
        l.dissipated_breaking_erg - l0.dissipated_breaking_erg,
        l.dissipated_damping_erg - l0.dissipated_damping_erg,
        l.boundary_work_erg - l0.boundary_work_erg,
    ]
}

/// Runs `a` for `before` steps, restarts it, runs both for `after` steps and compares the
/// whole state (module docs); returns the continued original for the callers' path checks.
fn restart_is_bit_identical(mut a: Engine, before: u64, after: u64) -> Engine {
    a.run(before);
    let mut b = restarted(&a);
    let (la0, lb0) = (a.ledger(), b.ledger());
    assert_eq!(la0.kinetic_erg(), lb0.kinetic_erg());
    assert_eq!(la0.stored_erg(), lb0.stored_erg());
    // Uneven pieces on the restarted side, so that the `run` call boundaries differ too.
    a.run(after);
    b.run(1);
    b.run(after - 1);
    assert!(a.positions() == b.positions(), "positions differ");
    assert!(a.velocities() == b.velocities(), "velocities differ");
    assert!(
        a.angular_velocities() == b.angular_velocities(),
        "spins differ"
    );
    assert!(a.contacts() == b.contacts(), "contact records differ");
    assert_eq!(a.box_side_cm(), b.box_side_cm());
    let (la, lb) = (a.ledger(), b.ledger());
    assert_eq!(la.kinetic_translation_erg, lb.kinetic_translation_erg);
    assert_eq!(la.kinetic_rotation_erg, lb.kinetic_rotation_erg);
    assert_eq!(
        [
            la.stored_normal_erg,
            la.stored_sliding_erg,
            la.stored_rolling_erg,
            la.stored_twisting_erg
        ],
        [
            lb.stored_normal_erg,
            lb.stored_sliding_erg,
            lb.stored_rolling_erg,
            lb.stored_twisting_erg
        ]
    );
    let tol = 1e-12 * la.scale_erg();
    for (k, (x, y)) in increments(&la, &la0)
        .iter()
        .zip(increments(&lb, &lb0))
        .enumerate()
    {
        assert!((x - y).abs() <= tol, "ledger term {k}: {x:e} vs {y:e}");
    }
    assert_eq!(a.virial_pressure_dyn_cm2(), b.virial_pressure_dyn_cm2());
    a
}

/// Open space: contacts break and form, pointers roll and slide.
#[test]
fn open_restart_is_bit_identical() {
    let a = restart_is_bit_identical(open_cluster(200, 500.0), 500, 500);
    let l = a.ledger();
    assert!(l.dissipated_rolling_erg > 0.0 && l.dissipated_breaking_erg > 0.0);
}

/// A fixed periodic box: wraps and contacts through the faces.
#[test]
fn periodic_fixed_restart_is_bit_identical() {
    let a = restart_is_bit_identical(periodic_gas(0.0, BoxMotion::MovingImages), 200, 200);
    assert!(a.contacts().iter().any(|r| r.shift != [0; 3]));
}

/// A box shrinking at 1000 cm/s, with moving images and with the affine remap: the side and
/// rate carry over, boundary work keeps accruing.
#[test]
fn shrinking_box_restart_is_bit_identical() {
    for motion in [BoxMotion::MovingImages, BoxMotion::Affine] {
        let a = restart_is_bit_identical(periodic_gas(-1000.0, motion), 200, 200);
        assert!(a.ledger().boundary_work_erg != 0.0);
        assert!(a.contacts().iter().any(|r| r.shift != [0; 3]));
    }
}
