//! `collision-sim run --vtk-every-tc T` end to end: the run's results are bit-identical with
//! and without the movie, the `.pvd` index lists `ceil(steps / F) + 1` frames at monotone
//! timesteps (F = round(T / dt_over_tc) steps, `docs/formats.md` "Collision movies"), and VTK's
//! own reader (PyPI `vtk`, `tests/python/read_movie.py`) opens every frame with the right
//! counts and fields. Under CI (`CI` or `PEBBLE_REQUIRE_TOOLS=1`) a missing `vtk` fails.

use std::path::{Path, PathBuf};
use std::process::Command;

use aggregate_gen::Aggregate;

const BIN: &str = env!("CARGO_BIN_EXE_collision-sim");
/// 3010 steps (the step cap, not a multiple of the 50-step sample interval or of F).
const MAX_STEPS: u64 = 3010;
/// 3.6 t_c at dt = 0.05 t_c: F = 72 steps, not a multiple of the 50-step sample interval, so
/// the run loop's advances are split at frame steps.
const EVERY_TC: f64 = 3.6;
const F_STEPS: u64 = 72;

fn pebble(dir: &Path) -> PathBuf {
    let state = jkr_contact::synthetic::lattice_pebble(5.0, 0.5, 3);
    let p = dir.join("pebble.json");
    Aggregate::from_state(jkr_contact::Material::ice(), state, None)
        .write(&p)
        .unwrap();
    p
}

fn run(pebble: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let max = MAX_STEPS.to_string();
    Command::new(BIN)
        .args([
            "run",
            "--v0-cm-s",
            "300",
            "--seed",
            "2",
            "--max-steps",
            &max,
        ])
        .arg("--pebble")
        .arg(pebble)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// summary.json without the two wall-clock keys, which differ between any two runs.
fn summary_without_timing(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("summary.json"))
        .unwrap()
        .lines()
        .filter(|l| !l.contains("\"wall_s\"") && !l.contains("\"monomer_steps_per_s\""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// (timestep_s, file) of every DataSet of a `.pvd`, parsed without an XML library.
fn pvd_datasets(text: &str) -> Vec<(f64, String)> {
    let attr = |line: &str, key: &str| {
        let start = line.find(&format!("{key}=\"")).unwrap() + key.len() + 2;
        line[start..start + line[start..].find('"').unwrap()].to_string()
    };
    text.lines()
        .filter(|l| l.trim_start().starts_with("<DataSet"))
        .map(|l| (attr(l, "timestep").parse().unwrap(), attr(l, "file")))
        .collect()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn movie_leaves_results_bit_identical_and_vtk_reads_it() {
    let tmp = tempfile::tempdir().unwrap();
    let p = pebble(tmp.path());
    let plain = tmp.path().join("plain");
    let movie = tmp.path().join("movie-run");
    let a = run(&p, &plain, &[]);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let b = run(&p, &movie, &["--vtk-every-tc", &EVERY_TC.to_string()]);
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));

    // Same physics and results, to the bit.
    assert_eq!(
        summary_without_timing(&plain),
        summary_without_timing(&movie)
    );
    for f in ["connections.csv", "contact_points.csv"] {
        assert_eq!(
            std::fs::read(plain.join(f)).unwrap(),
            std::fs::read(movie.join(f)).unwrap(),
            "{f} differs"
        );
    }
    assert!(!plain.join("movie").exists());
    assert!(plain.join("strip.png").is_file() && movie.join("strip.png").is_file());

    // The index: ceil(steps / F) + 1 frames at step k F (and the final step), in seconds.
    let s = summary(&movie);
    let steps = s["steps"].as_u64().unwrap();
    let dt_s = s["inputs"]["dt_s"].as_f64().unwrap();
    assert_eq!(steps, MAX_STEPS, "the run should reach the step cap");
    let expected_frames = steps.div_ceil(F_STEPS) + 1; // 42 + 1 = 43
    let pvd = std::fs::read_to_string(movie.join("movie/collision.pvd")).unwrap();
    let sets = pvd_datasets(&pvd);
    assert_eq!(sets.len() as u64, expected_frames);
    assert!(
        sets.windows(2).all(|w| w[1].0 > w[0].0),
        "timesteps not increasing"
    );
    for (k, (t, file)) in sets.iter().enumerate() {
        let step = (k as u64 * F_STEPS).min(steps);
        assert_eq!(*t, step as f64 * dt_s, "frame {k}");
        assert!(movie.join("movie").join(file).is_file(), "{file} missing");
    }

    // VTK's reader opens every frame.
    let Some(read) = read_with_vtk(&movie) else {
        return;
    };
    let n = s["inputs"]["monomers_per_pebble"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect::<Vec<_>>();
    let frames = read["frames"].as_array().unwrap();
    assert_eq!(frames.len() as u64, expected_frames);
    let times: Vec<f64> = read["timesteps_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(times, sets.iter().map(|s| s.0).collect::<Vec<_>>());
    for f in frames {
        assert_eq!(f["points"].as_u64().unwrap(), n[0] + n[1], "{f}");
        assert_eq!(f["verts"].as_u64().unwrap(), n[0] + n[1], "{f}");
        assert_eq!(f["velocity_components"].as_u64().unwrap(), 3, "{f}");
        assert_eq!(f["pebble_b"].as_u64().unwrap(), n[1], "{f}");
        assert_eq!(f["lines_cross_pebbles"], true, "{f}");
        assert_eq!(f["ids_in_order"], true, "{f}");
    }
    // The last frame is the final state: its lines are the summary's cross contacts, its
    // coordinations sum to twice the connections, and each contact point flags its two ends
    // (monomers may share points, so at most 2 N_con flags, at least one when N_con > 0).
    let last = frames.last().unwrap();
    let first = &frames[0];
    assert_eq!(last["lines"].as_u64(), s["n_cross_contacts_final"].as_u64());
    assert_eq!(
        last["coordination_sum"].as_u64().unwrap(),
        2 * s["n_connections_final"].as_u64().unwrap()
    );
    assert_eq!(
        first["coordination_sum"].as_u64().unwrap(),
        2 * s["n_connections_initial"].as_u64().unwrap()
    );
    let n_con = s["n_con"].as_u64().unwrap();
    let flags = last["contact_point_flags"].as_u64().unwrap();
    assert!(n_con > 0, "the test run should make contact points");
    assert!(
        flags >= 2 && flags <= 2 * n_con,
        "{flags} flags, N_con {n_con}"
    );
}

/// Runs `read_movie.py` (interpreter: `PEBBLE_PYTHON`, default `python3`); `None` when python
/// or its `vtk` module is missing outside CI.
fn read_with_vtk(run_dir: &Path) -> Option<serde_json::Value> {
    let required = std::env::var_os("CI").is_some_and(|v| !v.is_empty())
        || std::env::var("PEBBLE_REQUIRE_TOOLS").is_ok_and(|v| v == "1");
    let python = std::env::var("PEBBLE_PYTHON").unwrap_or_else(|_| "python3".into());
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/read_movie.py");
    let missing = |why: String| {
        assert!(
            !required,
            "{why}: CI needs it (pip install vtk; PEBBLE_PYTHON picks the interpreter)"
        );
        eprintln!("skipped the VTK reader check: {why} (pip install vtk)");
        None
    };
    let out = match Command::new(&python).arg(&script).arg(run_dir).output() {
        Ok(o) => o,
        Err(e) => return missing(format!("cannot run {python}: {e}")),
    };
    if out.status.code() == Some(3) {
        return missing(String::from_utf8_lossy(&out.stderr).trim().to_string());
    }
    assert!(
        out.status.success(),
        "read_movie.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(serde_json::from_slice(&out.stdout).unwrap())
}

/// Bad intervals exit non-zero before anything is written, naming the value and the range:
/// not finite or below one step (dt = 0.05 t_c), and 1 t_c = 20 steps, which at the default
/// cap of 2e6 steps could write ceil(2e6 / 20) + 1 = 100001 frames (> 20000).
#[test]
fn bad_intervals_are_refused_before_any_output() {
    let tmp = tempfile::tempdir().unwrap();
    let p = pebble(tmp.path());
    for (t, default_cap, says) in [
        ("0", false, "dt_over_tc = 0.05"),
        ("-2", false, "dt_over_tc = 0.05"),
        ("NaN", false, "dt_over_tc = 0.05"),
        ("inf", false, "dt_over_tc = 0.05"),
        ("0.01", false, "dt_over_tc = 0.05"),
        ("1", true, "100001 frames"),
    ] {
        let out = tmp.path().join(format!("run-{t}"));
        let o = if default_cap {
            Command::new(BIN)
                .args(["run", "--v0-cm-s", "300", "--vtk-every-tc", t])
                .arg("--pebble")
                .arg(&p)
                .arg("--out")
                .arg(&out)
                .output()
                .unwrap()
        } else {
            run(&p, &out, &["--vtk-every-tc", t])
        };
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{t} accepted");
        assert!(
            err.contains("vtk_every_tc = ") && err.contains(says),
            "{t}: {err}"
        );
        assert!(!out.exists(), "{t}: output written");
    }
}
