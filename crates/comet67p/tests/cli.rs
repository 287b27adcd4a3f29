//! The `comet67p` binary: outputs parse, keys carry units, bad input exits non-zero.

use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_comet67p"))
        .args(args)
        .output()
        .expect("binary runs")
}

fn ok_json(args: &[&str]) -> serde_json::Value {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

fn fails_with(args: &[&str], needle: &str) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(
        err.contains(needle),
        "{args:?}: stderr {err:?} lacks {needle:?}"
    );
}

#[test]
fn table_json_rows_have_the_issue_keys() {
    let v = ok_json(&[
        "table",
        "--material",
        "silicate",
        "--t-agg-pa",
        "100",
        "--points",
        "7",
        "--json",
    ]);
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 7);
    for key in [
        "phi_p",
        "a_over_rp",
        "v0_cm_s",
        "p_comp_pa",
        "p_cp_pa",
        "r_bounce_um",
    ] {
        assert!(
            rows.iter()
                .all(|r| r[key].as_f64().is_some_and(f64::is_finite)),
            "{key}"
        );
    }
    // First row at the Eq. 21 bound 0.2711, last at the 0.7 cap.
    assert!((rows[0]["phi_p"].as_f64().unwrap() - 0.2711).abs() < 1e-4);
    assert_eq!(rows[6]["phi_p"].as_f64().unwrap(), 0.7);
    // The last row by hand (docs/comet67p.md steps 1-5; silicate, Table 1: r0 = 1e-5 cm,
    // rho0 = 2.65, gamma = 20 erg/cm^2, xi_crit = 2e-7 cm; default comet: D = 4 km,
    // rho_bulk = 0.532, G = 6.6743e-8), phi = 0.7, T_agg = 100 Pa:
    let (phi, pi) = (0.7f64, std::f64::consts::PI);
    let phi_max = std::f64::consts::SQRT_2 * pi / 6.0;
    let r = &rows[6];
    let close = |key: &str, want: f64| {
        let got = r[key].as_f64().unwrap();
        assert!((got / want - 1.0).abs() < 1e-9, "{key}: {got} vs {want}");
    };
    // Eq. 19, 18: T_p = 6e5 Pa (20/100) phi^1.8 = 63 147.7 Pa, a/r_p = sqrt(T_agg/T_p).
    let x = (100.0 / (6e5 * 0.2 * phi.powf(1.8))).sqrt();
    close("a_over_rp", x);
    // Eq. 5: P_comp = (E_roll/r0^3)(1/phi - 1/phi_max)^-3, E_roll = 6 pi^2 gamma r0 xi_crit;
    // 4.972888e8 Pa (1 Pa = 10 dyn/cm^2).
    let e_roll = 6.0 * pi * pi * 20.0 * 1e-5 * 2e-7;
    let p_comp = e_roll / 1e-15 * (1.0 / phi - 1.0 / phi_max).powi(-3) / 10.0;
    close("p_comp_pa", p_comp);
    // Eq. 24 and P_c,p = P_c (r_p/a)^2: P_c = G (M/2)^2/(pi R^4) = 105.496 Pa, 66 621.4 Pa.
    let (big_r, rho_bulk) = (2e5f64, 0.532);
    let mass = 4.0 / 3.0 * pi * big_r.powi(3) * rho_bulk;
    let p_c = 6.6743e-8 * (mass / 2.0).powi(2) / (pi * big_r.powi(4)) / 10.0;
    close("p_cp_pa", p_c / (x * x));
    // Eqs. 6, 14 at phi_s = phi_p, C = 1.5: eps = (2 pi/(3C)) x (2+s)/(1+s)^2, phi_e =
    // phi_s (1 + eps), v0^2 = (2 C E_roll/m0)(phi_e/phi_s) x^3 [u_e^-2 - u_s^-2]: 298.592 cm/s.
    let (c, m0) = (1.5, 4.0 / 3.0 * pi * 1e-15 * 2.65);
    let s = (1.0 - x * x).sqrt();
    let phi_e = phi * (1.0 + 2.0 * pi / (3.0 * c) * x * (2.0 + s) / (1.0 + s).powi(2));
    let u = |p: f64| 1.0 / p - 1.0 / phi_max;
    let v0 =
        (2.0 * c * e_roll / m0 * (phi_e / phi) * x.powi(3) * (u(phi_e).powi(-2) - u(phi).powi(-2)))
            .sqrt();
    close("v0_cm_s", v0);
    // Eqs. 25, 26 (silicate pebbles at their own density 2.65): 0.0212892 um.
    let m_b = 2.4e-7 * (p_comp / 1e5).powf(-2.4) * (v0 / 100.0).powf(-4.0 / 3.0);
    close(
        "r_bounce_um",
        (3.0 * m_b / (4.0 * pi * 2.65 * phi)).cbrt() * 1e4,
    );
}

#[test]
fn table_csv_has_a_header_and_points_rows() {
    let out = run(&[
        "table",
        "--material",
        "ice",
        "--t-agg-pa",
        "1.5",
        "--points",
        "4",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "phi_p,a_over_rp,v0_cm_s,p_comp_pa,p_cp_pa,r_bounce_um"
    );
    assert_eq!(lines.len(), 5);
}

#[test]
fn summary_json_has_the_headline_keys() {
    let v = ok_json(&["summary", "--json"]);
    assert!((v["p_c_pa"].as_f64().unwrap() - 105.5).abs() < 0.1);
    let mats = v["materials"].as_array().unwrap();
    assert_eq!(mats.len(), 2);
    for m in mats {
        for key in [
            "phi_p_min",
            "a_over_rp_min",
            "a_over_rp_max",
            "phi_p_max_v0_below_threshold",
            "r_bounce_max_um",
            "p_c_pa",
        ] {
            assert!(m[key].as_f64().is_some(), "{key}");
        }
        let per = m["per_t_agg"].as_array().unwrap();
        assert_eq!(per.len(), 2);
        assert!(per[0].get("phi_p_p_comp_equals_p_cp").is_some());
    }
}

#[test]
fn params_file_and_flags_override_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("comet.json");
    std::fs::write(
        &path,
        r#"{"name": "test comet", "bulk_density_g_cm3": 0.4}"#,
    )
    .unwrap();
    let p = path.to_str().unwrap();
    let v = ok_json(&["--params", p, "params"]);
    assert_eq!(v["name"], "test comet");
    assert_eq!(v["bulk_density_g_cm3"].as_f64(), Some(0.4));
    // A flag beats the file; global flags may follow the subcommand.
    let v = ok_json(&["params", "--params", p, "--bulk-density-g-cm3", "0.3"]);
    assert_eq!(v["bulk_density_g_cm3"].as_f64(), Some(0.3));
    // 0.4 / (2.65 * 0.740480) = 0.20384.
    let v = ok_json(&["--params", p, "summary", "--material", "silicate", "--json"]);
    assert!((v["phi_p_min"].as_f64().unwrap() - 0.20384).abs() < 1e-5);
}

#[test]
fn figure_is_written_as_svg() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fig7.svg");
    let out = run(&["figure", "--out", path.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("ice pebbles") && svg.contains("silicate pebbles"));
    // Only the figure is left in the directory (the temporary file was renamed).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn bad_input_exits_non_zero_with_a_clear_message() {
    let table = |t: &'static str| ["table", "--material", "ice", "--t-agg-pa", t];
    fails_with(&table("0"), "t_agg_pa");
    fails_with(&table("-5"), "t_agg_pa");
    fails_with(
        &["table", "--material", "water", "--t-agg-pa", "1.5"],
        "unknown pebble material",
    );
    fails_with(
        &[
            "--bulk-density-g-cm3",
            "0.9",
            "table",
            "--material",
            "ice",
            "--t-agg-pa",
            "1.5",
        ],
        "too high for ice pebbles",
    );
    fails_with(
        &[
            "point",
            "--material",
            "ice",
            "--t-agg-pa",
            "1.5",
            "--phi-p",
            "0.3",
        ],
        "outside the allowed range",
    );
    fails_with(
        &[
            "point",
            "--material",
            "silicate",
            "--t-agg-pa",
            "1.5",
            "--phi-p",
            "0.72",
        ],
        "outside the allowed range",
    );
    fails_with(&["--t-agg-min-pa", "0", "summary"], "t_agg_min_pa");
    fails_with(
        &["--params", "/no/such/file.json", "summary"],
        "cannot read params file",
    );
    fails_with(
        &["--ice-material", "unobtainium", "summary"],
        "unknown material",
    );
}

/// Runs the binary with `args`, its stdout a pipe whose reader is gone before the first write
/// (`cmd | head -c0`): the CLI must exit 0 without a panic message (issue 21 §3).
fn assert_quiet_on_closed_stdout(args: &[&str]) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_comet67p"))
        .args(args)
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
    assert_quiet_on_closed_stdout(&["params"]);
    assert_quiet_on_closed_stdout(&["summary"]);
    assert_quiet_on_closed_stdout(&[
        "table",
        "--material",
        "ice",
        "--t-agg-pa",
        "1",
        "--points",
        "500",
    ]);
}

/// `table --points` is capped at contact_model::MAX_CURVE_POINTS, stated in --help.
#[test]
fn table_points_are_capped() {
    let cap = contact_model::MAX_CURVE_POINTS.to_string();
    fails_with(
        &[
            "table",
            "--material",
            "ice",
            "--t-agg-pa",
            "1",
            "--points",
            "5000000",
        ],
        &format!("in [2, {cap}]"),
    );
    let help = String::from_utf8(run(&["table", "--help"]).stdout).unwrap();
    assert!(help.contains(&cap), "{help}");
}
