//! The engine snapshot (`Engine::snapshot` / `Engine::from_snapshot`): an engine restored
//! from a snapshot that went through JSON continues bit-identically to the uninterrupted
//! engine, ledger and counters included, with damping, pair-list rebuilds and a moving
//! periodic box (docs/formats.md "Engine snapshot").

use glam::DVec3;
use jkr_contact::engine::EngineSnapshot;
use jkr_contact::synthetic::{lattice_gas, random_aggregate};
use jkr_contact::{Boundary, Engine, EngineConfig, Material, State};

/// Everything observable of an engine, compared with `==` (bit equality of every f64; no
/// NaN can occur in a finite run).
fn observe(e: &Engine) -> impl PartialEq + std::fmt::Debug {
    (
        e.positions().to_vec(),
        e.velocities().to_vec(),
        e.angular_velocities().to_vec(),
        e.contacts(),
        e.ledger(),
        (e.steps(), e.time_s().to_bits(), e.pair_list_rebuilds()),
        (e.box_side_cm(), e.box_rate_cm_s(), e.pair_list_len()),
    )
}

/// Runs `a` for `first` steps, snapshots it through JSON, then runs both `a` and the
/// restored engine for `second` steps in two calls and compares everything.
fn check_continuation(mut a: Engine, first: u64, second: u64) {
    a.run(first);
    let text = serde_json::to_string(&a.snapshot()).unwrap();
    let snap: EngineSnapshot = serde_json::from_str(&text).unwrap();
    // The JSON round trip is exact (serde_json's float_roundtrip).
    assert!(snap == a.snapshot(), "snapshot changed through JSON");
    let mut b = Engine::from_snapshot(snap).unwrap();
    assert_eq!(observe(&a), observe(&b));
    for k in [second / 3, second - second / 3] {
        a.run(k);
        b.run(k);
    }
    assert_eq!(observe(&a), observe(&b));
}

/// An open spinning cluster at 300 cm/s with damping k_n = 0.1: contacts break and form, the
/// pair list is rebuilt between the snapshot and the end (checked), and the damped first kick
/// after restoring uses the saved damping forces, not ones recomputed from v(t).
#[test]
fn damped_open_cluster_continues_bit_identically() {
    let m = Material::ice();
    let c = m.constants().unwrap();
    let (pos, vel) = random_aggregate(&m, 150, 3, 0.3, 300.0).unwrap();
    let n = pos.len();
    let w: Vec<DVec3> = (0..n)
        .map(|k| DVec3::new(1.0, -0.5, 0.25) * ((k % 7) as f64 - 3.0) * 100.0 / c.r0_cm)
        .collect();
    let state = State {
        positions_cm: pos,
        velocities_cm_s: vel,
        angular_velocities_rad_s: w,
        contacts: vec![],
    };
    let cfg = EngineConfig::with_default_dt(&c, 0.1, Boundary::Open);
    let mut probe = Engine::new(&m, state.clone(), cfg).unwrap();
    probe.run(400);
    let r0 = probe.pair_list_rebuilds();
    probe.run(1200);
    assert!(
        probe.pair_list_rebuilds() > r0,
        "no rebuild after the snapshot"
    );
    check_continuation(Engine::new(&m, state, cfg).unwrap(), 400, 1200);
}

/// A shrinking periodic box without damping (moving images, wraps, boundary work): the box
/// side, its rate and the boundary term continue exactly.
#[test]
fn shrinking_periodic_box_continues_bit_identically() {
    let m = Material::ice();
    let c = m.constants().unwrap();
    let (pos, vel, side) = lattice_gas(&m, 6, 2, 300.0).unwrap();
    let n = pos.len();
    let state = State {
        positions_cm: pos,
        velocities_cm_s: vel,
        angular_velocities_rad_s: vec![DVec3::ZERO; n],
        contacts: vec![],
    };
    let cfg = EngineConfig::with_default_dt(&c, 0.0, Boundary::Periodic { side_cm: side });
    let mut e = Engine::new(&m, state, cfg).unwrap();
    e.set_box_side(side, -0.05 * side / c.t_c_s * 0.01).unwrap();
    check_continuation(e, 300, 600);
}

/// A snapshot with a pair naming a monomer that does not exist is refused with the
/// engine's contact-index error, not a panic.
#[test]
fn bad_snapshot_is_refused() {
    let m = Material::ice();
    let c = m.constants().unwrap();
    let d = 2.0 * c.r0_cm - c.delta_0_cm;
    let e = Engine::new(
        &m,
        State::at_rest(vec![DVec3::ZERO, DVec3::new(d, 0.0, 0.0)]),
        EngineConfig::with_default_dt(&c, 0.0, Boundary::Open),
    )
    .unwrap();
    let mut v = serde_json::to_value(e.snapshot()).unwrap();
    v["pairs"][0]["j"] = 7.into();
    let snap: EngineSnapshot = serde_json::from_value(v.clone()).unwrap();
    let err = Engine::from_snapshot(snap).unwrap_err().to_string();
    assert!(err.contains("(0, 7)") && err.contains("< 2"), "{err}");
    v["pairs"][0]["j"] = 1.into();
    v["format_version"] = 99.into();
    let snap: EngineSnapshot = serde_json::from_value(v).unwrap();
    let err = Engine::from_snapshot(snap).unwrap_err().to_string();
    assert!(err.contains("format_version = 99"), "{err}");
}
