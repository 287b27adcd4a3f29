//! The `jkr-contact` binary: JSON keys with units, the pair command, errors with non-zero exit.

use std::process::Command;

fn cli(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_jkr-contact"))
        .args(args)
        .output()
        .expect("run jkr-contact")
}

#[test]
fn constants_json_has_every_constant_with_units() {
    let out = cli(&["constants", "--material", "ice", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "a0_cm",
        "f_c_dyn",
        "delta_c_cm",
        "delta_0_cm",
        "e_roll_erg",
        "e_break_erg",
        "t_c_s",
        "k_r_dyn_cm",
        "k_s_dyn_cm",
        "k_t_erg",
        "m0_g",
        "i0_g_cm2",
        "xi_s_crit_cm",
        "phi_t_crit_rad",
        "e_star_dyn_cm2",
        "g_star_dyn_cm2",
        "v_stick_cm_s",
    ] {
        assert!(v[key].as_f64().is_some_and(f64::is_finite), "{key}");
    }
    // docs/physics.md §6.1: a0(ice) = 1.2371e-6 cm.
    assert!((v["a0_cm"].as_f64().unwrap() / 1.2371e-6 - 1.0).abs() < 1e-4);
    let table = cli(&["constants", "--material", "silicate"]);
    assert!(table.status.success());
    assert!(String::from_utf8_lossy(&table.stdout).contains("e_roll_erg"));
}

#[test]
fn pair_reports_outcome_and_ledger() {
    let out = cli(&[
        "pair",
        "--material",
        "ice",
        "--v-rel-cm-s",
        "1000",
        "--json",
    ]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["outcome"], "bounce");
    let after = v["v_rel_after_cm_s"].as_f64().unwrap();
    // sqrt(1000^2 - 595.5^2) = 803.4 cm/s (docs/physics.md §6.1), 1 %.
    assert!((after / 803.4 - 1.0).abs() < 0.01, "{after}");
    assert!(v["ledger"]["dissipated_breaking_erg"].as_f64().unwrap() > 0.0);
    assert!(v["relative_energy_error"].as_f64().unwrap() < 1e-2);
    let slow = cli(&[
        "pair",
        "--material",
        "ice",
        "--v-rel-cm-s",
        "300",
        "--k-n",
        "0.1",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&slow.stdout).unwrap();
    assert_eq!(v["outcome"], "stick");
    assert!(v["ledger"]["dissipated_damping_erg"].as_f64().unwrap() > 0.0);
}

#[test]
fn bad_input_exits_non_zero_with_the_value_named() {
    for (args, needle) in [
        (
            vec!["constants", "--material", "unobtainium"],
            "unobtainium",
        ),
        (
            vec!["pair", "--material", "ice", "--v-rel-cm-s=-5", "--json"],
            "v_rel_cm_s = -5",
        ),
        (
            vec![
                "pair",
                "--material",
                "ice",
                "--v-rel-cm-s",
                "100",
                "--dt-over-tc",
                "0.9",
            ],
            "dt_over_tc = 0.9",
        ),
        (
            vec![
                "pair",
                "--material",
                "ice",
                "--v-rel-cm-s",
                "100",
                "--k-n=-1",
            ],
            "k_n = -1",
        ),
        (vec!["bench", "--threads", "0"], "--threads"),
        (
            vec!["compare", "--state", "no-such-state.json"],
            "no-such-state.json",
        ),
    ] {
        let out = cli(&args);
        assert!(!out.status.success(), "{args:?}");
        assert!(out.stdout.is_empty(), "nothing written for {args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// `compare` on two copies of a small state file: both entries reported with their size and
/// steps per call, half the calls each, the first state the reference (ratio 1); too
/// few calls are refused with the value named.
#[test]
fn compare_reports_each_state() {
    let m = jkr_contact::Material::ice();
    let (pos, vel) = jkr_contact::synthetic::random_aggregate(&m, 300, 4, 0.05, 100.0).unwrap();
    let state = jkr_contact::StateFile {
        material: m,
        state: jkr_contact::State::moving(pos, vel),
        box_side_cm: None,
    };
    let path = std::env::temp_dir().join(format!("jkr-compare-{}.json", std::process::id()));
    std::fs::write(&path, serde_json::to_vec(&state).unwrap()).unwrap();
    let f = path.to_str().unwrap();
    let out = cli(&[
        "compare",
        "--state",
        f,
        "--state",
        f,
        "--calls",
        "20",
        "--monomer-steps-per-call",
        "3000",
        "--json",
    ]);
    let few = cli(&["compare", "--state", f, "--calls", "3"]);
    let both = cli(&[
        "compare",
        "--state",
        f,
        "--threads",
        "1,2",
        "--calls",
        "14",
        "--monomer-steps-per-call",
        "3000",
        "--json",
    ]);
    let twice = cli(&["compare", "--state", f, "--threads", "2,2"]);
    std::fs::remove_file(&path).ok();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let st = v["states"].as_array().unwrap();
    assert_eq!(st.len(), 2);
    for e in st {
        assert_eq!(e["calls"], 10);
        assert_eq!(e["monomers"], 300);
        assert_eq!(e["steps_per_call"], 10); // 3000 / 300
        assert_eq!(e["file"], f);
    }
    assert_eq!(st[0]["median_ratio_to_first"], 1.0);
    assert!(!few.status.success());
    assert!(String::from_utf8_lossy(&few.stderr).contains("calls = 3"));
    // One state at 1 and 2 threads: two entries of the same file, 7 calls each, the
    // one-thread entry's speed-up over itself exactly 1.
    assert!(
        both.status.success(),
        "{}",
        String::from_utf8_lossy(&both.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&both.stdout).unwrap();
    let st = v["states"].as_array().unwrap();
    assert_eq!(st.len(), 2);
    assert_eq!(
        (st[0]["threads"].as_u64(), st[1]["threads"].as_u64()),
        (Some(1), Some(2))
    );
    assert!(st
        .iter()
        .all(|e| e["file"] == f && e["calls"] == 7 && e["state"] == 0));
    assert_eq!(st[0]["speedup_over_one_thread"], 1.0);
    assert!(st[1]["speedup_over_one_thread"].as_f64().unwrap() > 0.0);
    assert!(!twice.status.success());
    let e = String::from_utf8_lossy(&twice.stderr);
    assert!(e.contains("threads") && e.contains("= 2"), "{e}");
}

/// Runs `bin args` with its stdout a pipe whose reader is gone before the first write
/// (`cmd | head -c0`): the CLI must exit 0 without a panic message (issue 21 §3).
fn assert_quiet_on_closed_stdout(bin: &str, args: &[&str], dir: &std::path::Path) {
    let mut child = Command::new(bin)
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
}

#[test]
fn closed_stdout_exits_quietly() {
    let dir = std::env::temp_dir();
    let bin = env!("CARGO_BIN_EXE_jkr-contact");
    assert_quiet_on_closed_stdout(bin, &["constants", "--material", "ice"], &dir);
    assert_quiet_on_closed_stdout(
        bin,
        &["pair", "--material", "ice", "--v-rel-cm-s", "100"],
        &dir,
    );
}

/// `bench --state` refuses a state of 0 monomers and coordinates beyond 1e6 r0, naming the
/// file and the range (issue 21 §3).
#[test]
fn bench_refuses_empty_and_huge_states() {
    let dir = tempfile::tempdir().unwrap();
    let ice = serde_json::json!({"name": "ice", "r0_cm": 1e-5, "density_g_cm3": 1.0,
        "surface_energy_erg_cm2": 100.0, "poisson_ratio": 0.25,
        "young_modulus_dyn_cm2": 7e10, "xi_crit_cm": 8e-8});
    let cases = [
        ("empty.json", serde_json::json!([]), "0 monomers"),
        (
            "huge.json",
            serde_json::json!([[0.0, 0.0, 0.0], [1e300, 0.0, 0.0]]),
            "positions_cm[1]",
        ),
    ];
    for (name, pos, needle) in cases {
        let n = pos.as_array().unwrap().len();
        let zeros = vec![[0.0; 3]; n];
        let v = serde_json::json!({"material": ice, "positions_cm": pos,
            "velocities_cm_s": zeros, "angular_velocities_rad_s": zeros, "contacts": []});
        let p = dir.path().join(name);
        std::fs::write(&p, v.to_string()).unwrap();
        let out = cli(&["bench", "--state", p.to_str().unwrap(), "--steps", "2"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{name}: {err}");
        assert!(err.contains(name) && err.contains(needle), "{err}");
    }
}

/// A missing material file is "no such file" naming the path, not "unknown material"; a bare
/// unknown name stays "unknown material" (issue 21 §4).
#[test]
fn missing_material_file_is_no_such_file() {
    for spec in ["no-such-dir/m.json", "missing-material.json"] {
        let out = cli(&["constants", "--material", spec]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success());
        assert!(err.contains(spec) && err.contains("No such file"), "{err}");
        assert!(!err.contains("unknown material"), "{err}");
    }
    let out = cli(&["constants", "--material", "unobtainium"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown material 'unobtainium'"));
}
