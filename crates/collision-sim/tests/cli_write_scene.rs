//! `collision-sim run --write-scene`: the initial two-pebble state as a jkr-contact engine
//! state, written without running the collision.

use std::process::{Command, Output};

use aggregate_gen::Aggregate;
use jkr_contact::engine::StateFile;

/// [`jkr_contact::synthetic::compact_pebble`] as an open ice aggregate.
fn compact_pebble(n: usize, seed: u64) -> Aggregate {
    let state = jkr_contact::synthetic::compact_pebble(n, seed);
    Aggregate::from_state(jkr_contact::Material::ice(), state, None)
}

fn cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_collision-sim"))
        .args(args)
        .output()
        .expect("run collision-sim")
}

/// Two copies of a 20-monomer pebble: 40 monomers with both pebbles' contacts; pebble A
/// (indices 0..20) and B approach at v0 = 100 cm/s along x with zero total momentum (the
/// scene's construction, `Scene::build`); the file builds an engine; no run folder appears.
#[test]
fn write_scene_writes_the_engine_state_and_does_not_run() {
    let tmp = tempfile::tempdir().unwrap();
    let pebble = compact_pebble(20, 1);
    let pebble_path = tmp.path().join("p.json");
    pebble.write(&pebble_path).unwrap();
    let scene = tmp.path().join("scene.json");
    let out = tmp.path().join("out");
    let o = cli(&[
        "run",
        "--pebble",
        pebble_path.to_str().unwrap(),
        "--v0-cm-s",
        "100",
        "--seed",
        "3",
        "--out",
        out.to_str().unwrap(),
        "--write-scene",
        scene.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.exists(), "--write-scene must not run the collision");
    let st: StateFile = serde_json::from_slice(&std::fs::read(&scene).unwrap()).unwrap();
    assert_eq!(st.state.positions_cm.len(), 40);
    assert_eq!(st.state.contacts.len(), 2 * pebble.state.contacts.len());
    assert_eq!(st.box_side_cm, None);
    let mean_vx = |r: std::ops::Range<usize>| {
        st.state.velocities_cm_s[r.clone()]
            .iter()
            .map(|v| v.x)
            .sum::<f64>()
            / r.len() as f64
    };
    let (va, vb) = (mean_vx(0..20), mean_vx(20..40));
    // Relative speed v0 and zero momentum, to rounding (|v| ~ 50 cm/s, 20 terms each).
    assert!((va - vb - 100.0).abs() < 1e-9, "va {va} vb {vb}");
    assert!((va + vb).abs() < 1e-9, "va {va} vb {vb}");
    let c = st.material.constants().unwrap();
    let n_contacts = st.state.contacts.len();
    let e = jkr_contact::Engine::new(
        &st.material,
        st.state,
        jkr_contact::EngineConfig::with_default_dt(&c, 0.0, jkr_contact::Boundary::Open),
    )
    .unwrap();
    assert_eq!(e.contact_count(), n_contacts);
}

/// Bad input with --write-scene: refused naming the value, no file left behind.
#[test]
fn write_scene_refuses_bad_speed_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let pebble_path = tmp.path().join("p.json");
    compact_pebble(20, 1).write(&pebble_path).unwrap();
    let scene = tmp.path().join("scene.json");
    let o = cli(&[
        "run",
        "--pebble",
        pebble_path.to_str().unwrap(),
        "--v0-cm-s",
        "-5",
        "--write-scene",
        scene.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("v0_cm_s"));
    assert!(!scene.exists());
}
