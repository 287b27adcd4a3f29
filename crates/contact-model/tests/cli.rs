//! The `contact-model` binary: JSON keys with units, CSV tables, figures, and bad input
//! (clear message naming the value and range, non-zero exit, no panic).

use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_contact-model"))
        .args(args)
        .output()
        .unwrap()
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = run(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn fails_with(args: &[&str], needles: &[&str]) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: '{n}' not in: {err}");
    }
}

/// v0 and contact invert each other through the CLI to 1e-12 in a/r_p; keys as issue 5 lists
/// them; v0 = 1e5 cm/s at phi_s = 0.1 is beyond v0_max = 2757.8 cm/s, hence saturated at 1.
#[test]
fn v0_contact_power_law_json() {
    let v = json(&[
        "--json",
        "v0",
        "--material",
        "ice",
        "--phi-s",
        "0.1",
        "--a-over-rp",
        "0.2",
    ]);
    let v0 = v["v0_cm_s"].as_f64().unwrap();
    let c = json(&[
        "--json",
        "contact",
        "--material",
        "ice",
        "--phi-s",
        "0.1",
        "--v0-cm-s",
        &v0.to_string(),
    ]);
    assert!((c["a_over_rp"].as_f64().unwrap() - 0.2).abs() < 1e-12);
    assert_eq!(c["saturated"], false);
    assert!(c["phi_e"].as_f64().is_some() && c["n_con_norm"].as_f64().is_some());
    let s = json(&[
        "--json",
        "contact",
        "--material",
        "ice",
        "--phi-s",
        "0.1",
        "--v0-cm-s",
        "1e5",
    ]);
    assert_eq!(s["saturated"], true);
    assert_eq!(s["a_over_rp"], 1.0);
    let p = json(&[
        "--json",
        "power-law",
        "--material",
        "silicate",
        "--phi-s",
        "0.3",
        "--v0-cm-s",
        "1e-3",
    ]);
    // The corrected low-velocity law (docs/contact-model.md §4), by hand from Table 1
    // (silicate: r0 = 1e-5 cm, rho0 = 2.65, gamma = 20, xi_crit = 2e-7 cm; E_roll =
    // 6 pi^2 gamma r0 xi_crit, m0 = (4/3) pi r0^3 rho0): a/r_p = (m0/(2 pi E_roll))^(1/4)
    // (1 - phi_s/phi_max)^(3/4) (v0/phi_s)^(1/2) = 1.149238e-3.
    let phi_max = std::f64::consts::SQRT_2 * std::f64::consts::PI / 6.0;
    let pi = std::f64::consts::PI;
    let (e_sil, m0_sil) = (
        6.0 * pi * pi * 20.0 * 1e-5 * 2e-7,
        4.0 / 3.0 * pi * 1e-15 * 2.65,
    );
    let want = (m0_sil / (2.0 * pi * e_sil)).powf(0.25)
        * (1.0 - 0.3 / phi_max).powf(0.75)
        * (1e-3f64 / 0.3).sqrt();
    let got = p["a_over_rp"].as_f64().unwrap();
    assert!((got / want - 1.0).abs() < 1e-12, "{got} vs {want}");
    let v2 = json(&[
        "--json",
        "v0",
        "--material",
        "ice",
        "--phi-s",
        "0.1",
        "--a-over-rp",
        "0.2",
        "--model",
        "2",
    ]);
    // Model 2 (docs/contact-model.md §1, Appendix A) by hand, ice (r0 = 1e-5 cm, rho0 = 1,
    // gamma = 100, xi_crit = 8e-8 cm), C_2 = 7.1, x = a/r_p = 0.2, s = sqrt(1 - x^2):
    // eps = (2 pi/(3 C_2)) (2 + s)/(1 + s), phi_e = phi_s (1 + eps), and the energy balance
    // with the compressed volume C_2 a^2 delta, delta/r_p = 1 - s:
    // v0^2 = (2 C_2 E_roll/m0) (phi_e/phi_s) x^2 (1 - s) [u_e^-2 - u_s^-2],
    // u = 1/phi - 1/phi_max: v0 = 18.77572 cm/s.
    let (e_ice, m0_ice) = (6.0 * pi * pi * 100.0 * 1e-5 * 8e-8, 4.0 / 3.0 * pi * 1e-15);
    let (c2, phi_s, x) = (7.1, 0.1, 0.2f64);
    let s = (1.0 - x * x).sqrt();
    let phi_e = phi_s * (1.0 + 2.0 * pi / (3.0 * c2) * (2.0 + s) / (1.0 + s));
    let u = |phi: f64| 1.0 / phi - 1.0 / phi_max;
    let want = (2.0 * c2 * e_ice / m0_ice
        * (phi_e / phi_s)
        * x
        * x
        * (1.0 - s)
        * (u(phi_e).powi(-2) - u(phi_s).powi(-2)))
    .sqrt();
    let got = v2["v0_cm_s"].as_f64().unwrap();
    assert!((got / want - 1.0).abs() < 1e-12, "{got} vs {want}");
}

/// Expected: the CSV header of docs/contact-model.md §8, K rows, exact decade end points.
#[test]
fn curve_csv_and_json() {
    let out = run(&[
        "curve",
        "--material",
        "ice",
        "--phi-s",
        "0.2",
        "--v0-min",
        "1",
        "--v0-max",
        "1000",
        "--points",
        "4",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "v0_cm_s,a_over_rp,phi_e,n_con_norm,saturated,power_law_a_over_rp"
    );
    assert_eq!(lines.len(), 5);
    assert!(lines[4].starts_with("1000,"));
    let j = json(&[
        "--json",
        "curve",
        "--material",
        "ice",
        "--phi-s",
        "0.2",
        "--v0-min",
        "1",
        "--v0-max",
        "1000",
        "--points",
        "3",
    ]);
    assert_eq!(j.as_array().unwrap().len(), 3);
}

/// Expected: noise-free synthetic data (C = 1.5, C_con = 0.72) fitted back to 1e-6 with
/// sigma^2 < 1e-10; every figure is written and is SVG; MC and Table 2 commands succeed.
#[test]
fn synth_fit_figures_mc() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("d.csv");
    let d = data.to_str().unwrap();
    assert!(run(&["synth", "--out", d, "--noise-dex", "0"])
        .status
        .success());
    let f = json(&["--json", "fit", "--data", d]);
    assert!((f["best"].as_f64().unwrap() - 1.5).abs() < 1e-6);
    assert!(f["sigma2_min"].as_f64().unwrap() < 1e-10);
    assert!(f["curve"].as_array().unwrap().len() > 100);
    let f = json(&[
        "--json", "fit", "--data", d, "--what", "c-con", "--v0-min", "20",
    ]);
    assert!((f["best"].as_f64().unwrap() - 0.72).abs() < 1e-6);
    let svg = dir.path().join("figs");
    let fig = json(&[
        "--json",
        "figures",
        "--out",
        svg.to_str().unwrap(),
        "--data",
        d,
    ]);
    assert_eq!(fig["written"].as_array().unwrap().len(), 11);
    for name in [
        "fig4_ice.svg",
        "fig4_silicate.svg",
        "fig6_n_con_ice.svg",
        "fig7_sigma2_c_con.svg",
        "fig8_sigma2_c.svg",
        "fig9_power_law_ice.svg",
        "fig10_model2_silicate.svg",
        "fig10_sigma2_c2.svg",
    ] {
        let text = std::fs::read_to_string(svg.join(name)).unwrap();
        assert!(text.starts_with("<svg"), "{name}");
    }
    let m = json(&[
        "--json", "mc-error", "--n-par", "100", "--trials", "50", "--seed", "3",
    ]);
    assert!(m["mean"].as_f64().is_some() && m["std"].as_f64().is_some());
    let t = run(&["mc-error", "--table"]);
    assert!(String::from_utf8(t.stdout).unwrap().contains("10000"));
}

/// Expected: issue 5 'Bad input' list; the message names the value and the allowed range,
/// the exit status is non-zero and nothing panics.
#[test]
fn bad_input_is_a_clear_error() {
    fails_with(
        &[
            "v0",
            "--material",
            "ice",
            "--phi-s",
            "0.8",
            "--a-over-rp",
            "0.2",
        ],
        &["phi_s = 0.8", "0.7404"],
    );
    fails_with(
        &[
            "v0",
            "--material",
            "ice",
            "--phi-s",
            "0",
            "--a-over-rp",
            "0.2",
        ],
        &["phi_s = 0", "(0, "],
    );
    fails_with(
        &[
            "v0",
            "--material",
            "ice",
            "--phi-s",
            "0.1",
            "--a-over-rp",
            "1.5",
        ],
        &["a_over_rp = 1.5", "(0, 1]"],
    );
    fails_with(
        &[
            "v0",
            "--material",
            "ice",
            "--phi-s",
            "0.4",
            "--a-over-rp",
            "0.9",
        ],
        &["a_over_rp = 0.9", "phi_max"],
    );
    fails_with(
        &[
            "contact",
            "--material",
            "ice",
            "--phi-s",
            "0.1",
            "--v0-cm-s",
            "-3",
        ],
        &["v0_cm_s = -3", "> 0"],
    );
    fails_with(
        &[
            "contact",
            "--material",
            "ice",
            "--phi-s",
            "0.1",
            "--v0-cm-s",
            "NaN",
        ],
        &["v0_cm_s = NaN"],
    );
    fails_with(
        &[
            "contact",
            "--material",
            "ice",
            "--phi-s",
            "inf",
            "--v0-cm-s",
            "1",
        ],
        &["phi_s = inf"],
    );
    fails_with(
        &[
            "contact",
            "--material",
            "unobtainium",
            "--phi-s",
            "0.1",
            "--v0-cm-s",
            "1",
        ],
        &["unobtainium"],
    );
    fails_with(
        &[
            "v0",
            "--material",
            "ice",
            "--phi-s",
            "0.1",
            "--a-over-rp",
            "0.2",
            "--model",
            "3",
        ],
        &["3"],
    );
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("e.csv");
    let ps = p.to_str().unwrap();
    std::fs::write(&p, "").unwrap();
    fails_with(&["fit", "--data", ps], &["no data rows"]);
    std::fs::write(&p, "material,phi_s,n_p,v0_cm_s,a_over_rp,n_con,r_p_cm,r0_cm\nice,0.1,8555,60,0.3,10,4.4e-4,1e-5\n").unwrap();
    fails_with(&["fit", "--data", ps], &["at least 2"]);
    std::fs::write(&p, "material,phi_s,n_p,v0_cm_s,a_over_rp,n_con,r_p_cm,r0_cm\nice,0.1,8555,60,x,10,4.4e-4,1e-5\n").unwrap();
    fails_with(&["fit", "--data", ps], &["line 2"]);
    fails_with(
        &["fit", "--data", "/nonexistent/file.csv"],
        &["/nonexistent/file.csv"],
    );
    let j = dir.path().join("bad.json");
    std::fs::write(&j, "[{\"material\": \"ice\"}]").unwrap();
    fails_with(&["fit", "--data", j.to_str().unwrap()], &["malformed JSON"]);
}

/// Runs the binary with `args`, its stdout a pipe whose reader is gone before the first write
/// (`cmd | head -c0`): the CLI must exit 0 without a panic message (issue 21 §3).
fn assert_quiet_on_closed_stdout(args: &[&str]) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_contact-model"))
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
    let m = ["--material", "ice", "--phi-s", "0.2"];
    let mut curve = vec!["curve"];
    curve.extend(m);
    curve.extend(["--v0-min", "1", "--v0-max", "1000", "--points", "2000"]);
    assert_quiet_on_closed_stdout(&curve);
    let mut v0 = vec!["--json", "v0"];
    v0.extend(m);
    v0.extend(["--a-over-rp", "0.3"]);
    assert_quiet_on_closed_stdout(&v0);
}

/// Curve sizes are capped at MAX_CURVE_POINTS, stated in --help and named in the error.
#[test]
fn curve_points_are_capped() {
    let cap = contact_model::MAX_CURVE_POINTS.to_string();
    let range = format!("in [2, {cap}]");
    fails_with(
        &[
            "curve",
            "--material",
            "ice",
            "--phi-s",
            "0.2",
            "--v0-min",
            "1",
            "--v0-max",
            "10",
            "--points",
            "5000000",
        ],
        &["points = 5000000", &range],
    );
    let help = String::from_utf8(run(&["curve", "--help"]).stdout).unwrap();
    assert!(help.contains(&cap), "{help}");
    let help = String::from_utf8(run(&["fit", "--help"]).stdout).unwrap();
    assert!(help.contains(&cap), "{help}");
}
