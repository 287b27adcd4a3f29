//! Fits skip the points the model cannot describe and say so; bootstrap intervals (issue 18 §1).

use std::path::Path;
use std::process::Command;

use contact_model::data::{fit_points, select_points, write_rows_csv, PebbleKey, RowExtras};
use contact_model::{
    bootstrap, fit_c, fit_c_con, synthetic_rows, DataRow, FitOptions, FitPoint, FitTarget,
    Material, ModelError, Resample, Selection, SkipReason, SyntheticSpec,
};

fn spec(noise_dex: f64, seed: u64) -> SyntheticSpec {
    SyntheticSpec {
        material: "ice".into(),
        phi_s: vec![0.1, 0.2, 0.3, 0.4],
        v0_cm_s: contact_model::fit::log_grid(20.0, 2000.0, 10),
        c: 1.5,
        c_con: 0.72,
        noise_dex,
        seed,
        r_p_over_r0: 44.0,
    }
}

fn bad_row() -> DataRow {
    DataRow {
        material: "ice".into(),
        phi_s: 0.1,
        n_p: 8518,
        v0_cm_s: 3000.0,
        a_over_rp: 1.02,
        n_con: 400.0,
        r_p_cm: 4.4e-4,
        r0_cm: Material::ice().r0_cm,
    }
}

fn cli(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_contact-model"))
        .args(args)
        .output()
        .unwrap()
}

/// Issue 18 "Done when": a data file with an a/r_p = 1.02 row fits the rest, reports
/// n_skipped >= 1 under its reason, and `--bootstrap 500` brackets the best fit:
/// ci95_low < best < ci95_high. Bad B is refused naming the value and the range [2, 10000].
#[test]
fn cli_fit_skips_the_bad_row_and_brackets_the_best_fit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.csv");
    let mut rows = synthetic_rows(&spec(0.05, 1)).unwrap();
    rows.push(bad_row());
    write_rows_csv(&path, &rows).unwrap();
    let p = path.to_str().unwrap();
    let out = cli(&[
        "--json",
        "fit",
        "--data",
        p,
        "--bootstrap",
        "500",
        "--seed",
        "7",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let f = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    assert_eq!(v["n_skipped"], 1);
    assert_eq!(v["skipped"]["a_over_rp_at_least_1"], 1);
    assert_eq!(v["n_used"].as_u64().unwrap() as usize, rows.len() - 1);
    assert!(
        f("ci95_low") < f("best") && f("best") < f("ci95_high"),
        "{v}"
    );
    assert!(f("ci95_low") <= f("bootstrap_median") && f("bootstrap_median") <= f("ci95_high"));
    assert_eq!(v["bootstrap"]["resample"], "points");
    // The same seed gives the same interval (Pcg64 stream from the seed).
    let again = cli(&[
        "--json",
        "fit",
        "--data",
        p,
        "--bootstrap",
        "500",
        "--seed",
        "7",
    ]);
    let w: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(v["ci95_low"], w["ci95_low"]);
    for b in ["0", "1", "10001"] {
        let out = cli(&["fit", "--data", p, "--bootstrap", b]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && !err.contains("panicked"));
        assert!(
            err.contains(&format!("bootstrap = {b}")) && err.contains("[2, 10000]"),
            "{err}"
        );
    }
}

/// A fit with fewer than 2 usable points is an error that counts what was skipped and why.
#[test]
fn too_few_usable_points_is_a_clear_error() {
    let good = fit_points(
        Path::new("synthetic"),
        &synthetic_rows(&spec(0.0, 1)).unwrap(),
        &Selection::default(),
    )
    .unwrap();
    let mut pts: Vec<FitPoint> = vec![good[0].clone(); 3];
    pts[1].a_over_rp = 1.02;
    pts[2].v0_cm_s = f64::INFINITY;
    let e = fit_c(&pts, &FitOptions::default_for(FitTarget::C)).unwrap_err();
    assert!(matches!(e, ModelError::TooFewPoints { got: 1, .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("got 1")
            && msg.contains("1 a_over_rp_at_least_1")
            && msg.contains("1 non_finite"),
        "{msg}"
    );
}

/// A point that only a constant above the bracket could reach (phi_s = 0.4, a/r_p = 0.999:
/// phi_e reaches phi_max unless C > phi_s g(x)/(phi_max - phi_s) = 4.6, with g = (2 pi/3) x (2+s)/(1+s)^2,
/// above the bracket [0.1, 4] used here) is skipped as `saturated` instead of emptying the bracket; the C_con
/// fit skips N_con = 0 as `no_contact_points`.
#[test]
fn saturated_and_contactless_points_are_skipped() {
    let mut pts = fit_points(
        Path::new("synthetic"),
        &synthetic_rows(&spec(0.0, 1)).unwrap(),
        &Selection::default(),
    )
    .unwrap();
    let mut sat = pts[0].clone();
    sat.phi_s = 0.4;
    sat.a_over_rp = 0.999;
    pts.push(sat.clone());
    let mut opts = FitOptions::default_for(FitTarget::C);
    opts.c_max = 4.0;
    let r = fit_c(&pts, &opts).unwrap();
    assert_eq!(r.skipped.get(&SkipReason::Saturated), Some(&1));
    // Noise-free data from C = 1.5: the rest still gives 1.5 to 1e-6.
    assert!((r.best / 1.5 - 1.0).abs() < 1e-6, "{}", r.best);
    let mut zero = pts[0].clone();
    zero.n_con_norm = 0.0;
    pts.push(zero);
    let r = fit_c_con(&pts, &FitOptions::default_for(FitTarget::CCon)).unwrap();
    assert_eq!(r.skipped.get(&SkipReason::NoContactPoints), Some(&1));
    assert_eq!(r.n_skipped, r.skipped.values().sum::<usize>());
}

/// Coverage of the point bootstrap on data drawn from the model: 40 data sets (seeds 1-40) of
/// about 38 points with 0.05 dex Gaussian scatter in log10 v0, true C = 1.5, B = 200 each.
/// A 95% interval should cover 1.5 in about 38 of 40; the binomial spread is sqrt(40 * 0.95 *
/// 0.05) = 1.4, and the percentile interval undercovers a little at this size, so the test
/// asks for at least 34 (a miss rate over 3x the nominal fails). It also checks the interval's
/// width against the scatter of the 40 best fits: the mean width over 2 x 1.96 x std(best) must be
/// in [0.6, 1.6] (a calibrated interval gives 1).
#[test]
fn bootstrap_interval_covers_the_true_constant() {
    let mut opts = FitOptions::default_for(FitTarget::C);
    opts.curve_points = 40;
    let (mut covered, mut widths, mut bests) = (0, Vec::new(), Vec::new());
    for seed in 1..=40 {
        let rows = synthetic_rows(&spec(0.05, seed)).unwrap();
        let pts = fit_points(Path::new("synthetic"), &rows, &Selection::default()).unwrap();
        let best = fit_c(&pts, &opts).unwrap().best;
        let b = bootstrap(&pts, None, 200, seed, |p| fit_c(p, &opts)).unwrap();
        assert_eq!((b.resample, b.n_failed), (Resample::Points, 0));
        if b.ci95_low < 1.5 && 1.5 < b.ci95_high {
            covered += 1;
        }
        widths.push(b.ci95_high - b.ci95_low);
        bests.push(best);
    }
    assert!(covered >= 34, "covered {covered} of 40");
    let n = bests.len() as f64;
    let mean = bests.iter().sum::<f64>() / n;
    let std = (bests.iter().map(|b| (b - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let ratio = widths.iter().sum::<f64>() / n / (2.0 * 1.96 * std);
    assert!(
        (0.6..=1.6).contains(&ratio),
        "width ratio {ratio}, std {std}"
    );
}

/// With a realization column the bootstrap resamples whole pebbles within each (material,
/// phi_s, n_p) stratum. Here each pebble has its own offset of v0 (pebble-to-pebble scatter
/// 0.1 dex, within-pebble scatter 0.01 dex): the points of a pebble are correlated, so the
/// pebble interval must be wider than the point interval (by about sqrt(points per pebble) ~ 3
/// in the ideal case; the test asks for > 1.5). Deterministic for a seed.
#[test]
fn realizations_make_the_bootstrap_resample_pebbles() {
    let mut rows = Vec::new();
    let mut extras = Vec::new();
    for k in 0..4u64 {
        let mut part = synthetic_rows(&spec(0.01, 100 + k)).unwrap();
        // One pebble offset per (phi_s, realization): a fixed pseudo-random +-0.1 dex pattern.
        for r in &mut part {
            let sign = if ((r.phi_s * 10.0).round() as u64 + k) % 2 == 0 {
                1.0
            } else {
                -1.0
            };
            r.v0_cm_s *= 10f64.powf(0.1 * sign * (1.0 + 0.3 * k as f64) / 1.45);
        }
        extras.extend(part.iter().map(|_| RowExtras {
            valid: Some(true),
            realization: Some(k),
        }));
        rows.extend(part);
    }
    let sel = select_points(
        Path::new("synthetic"),
        &rows,
        &extras,
        &Selection::default(),
    )
    .unwrap();
    let opts = FitOptions {
        curve_points: 40,
        ..FitOptions::default_for(FitTarget::C)
    };
    let pebbles: &[PebbleKey] = &sel.pebbles;
    let by_pebble = bootstrap(&sel.points, Some(pebbles), 300, 3, |p| fit_c(p, &opts)).unwrap();
    let by_point = bootstrap(&sel.points, None, 300, 3, |p| fit_c(p, &opts)).unwrap();
    assert_eq!(by_pebble.resample, Resample::Pebbles);
    assert_eq!(by_pebble.n_units, 16, "4 phi_s x 4 realizations");
    let w = |b: &contact_model::BootstrapResult| b.ci95_high - b.ci95_low;
    assert!(
        w(&by_pebble) > 1.5 * w(&by_point),
        "{by_pebble:?} {by_point:?}"
    );
    let again = bootstrap(&sel.points, Some(pebbles), 300, 3, |p| fit_c(p, &opts)).unwrap();
    assert_eq!(by_pebble, again);
}
