//! The CLI's answers to bad input: a clear message, a non-zero exit, nothing written.

use std::path::Path;
use std::process::{Command, Output};

use aggregate_gen::Aggregate;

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

fn write_pebble(dir: &Path, name: &str, agg: &aggregate_gen::Aggregate) -> String {
    let p = dir.join(name);
    agg.write(&p).unwrap();
    p.display().to_string()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn bad_speeds_fail_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let pebble = write_pebble(tmp.path(), "p.json", &compact_pebble(20, 1));
    let out = tmp.path().join("out");
    for v0 in ["0", "-5", "NaN", "inf"] {
        let o = cli(&[
            "run",
            "--pebble",
            &pebble,
            "--v0-cm-s",
            v0,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!o.status.success(), "v0 = {v0} accepted");
        assert!(stderr(&o).contains("v0_cm_s"), "{}", stderr(&o));
        assert!(!out.exists());
    }
}

#[test]
fn disconnected_pebble_and_two_materials_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let good = compact_pebble(20, 2);
    let mut loose = good.clone();
    loose.state.contacts.retain(|c| c.i != 19 && c.j != 19);
    let mut sil = good.clone();
    sil.material = jkr_contact::Material::silicate();
    let good_p = write_pebble(tmp.path(), "good.json", &good);
    let loose_p = write_pebble(tmp.path(), "loose.json", &loose);
    let sil_p = write_pebble(tmp.path(), "sil.json", &sil);
    let out = tmp.path().join("out");
    let o = cli(&[
        "run",
        "--pebble",
        &loose_p,
        "--v0-cm-s",
        "100",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("not one connected body"),
        "{}",
        stderr(&o)
    );
    let o = cli(&[
        "run",
        "--pebble",
        &good_p,
        "--pebble-b",
        &sil_p,
        "--v0-cm-s",
        "100",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("different materials"), "{}", stderr(&o));
    let o = cli(&[
        "run",
        "--pebble",
        "/nonexistent.json",
        "--v0-cm-s",
        "100",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("/nonexistent.json"), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn finished_folder_is_skipped_with_a_message() {
    let tmp = tempfile::tempdir().unwrap();
    let pebble = write_pebble(tmp.path(), "p.json", &compact_pebble(20, 3));
    let out = tmp.path().join("done");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("summary.json"), b"{\"outcome\":\"stick\"}\n").unwrap();
    let o = cli(&[
        "run",
        "--pebble",
        &pebble,
        "--v0-cm-s",
        "100",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("skip") && stderr(&o).contains("--force"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        "{\"outcome\":\"stick\"}\n"
    );
}

/// Runs the binary with `args`, its stdout a pipe whose reader is gone before the first write
/// (`cmd | head -c0`): the CLI must exit 0 without a panic message (issue 21 §3).
fn assert_quiet_on_closed_stdout(args: &[&str]) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_collision-sim"))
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

/// `run --json` on a folder that already holds a finished run prints its summary.json.
#[test]
fn closed_stdout_exits_quietly() {
    let tmp = tempfile::tempdir().unwrap();
    let pebble = write_pebble(tmp.path(), "p.json", &compact_pebble(20, 1));
    let out = tmp.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("summary.json"), "{\"outcome\": \"stick\"}\n").unwrap();
    let out = out.display().to_string();
    let args = [
        "run",
        "--pebble",
        &pebble,
        "--v0-cm-s",
        "100",
        "--out",
        &out,
        "--json",
    ];
    assert_quiet_on_closed_stdout(&args);
}

/// Limits are printed as numbers, not as constant names (issue 21 §4).
#[test]
fn dt_limit_is_a_number() {
    let tmp = tempfile::tempdir().unwrap();
    let pebble = write_pebble(tmp.path(), "p.json", &compact_pebble(20, 1));
    let o = cli(&[
        "run",
        "--pebble",
        &pebble,
        "--v0-cm-s",
        "100",
        "--dt-over-tc",
        "5",
    ]);
    let e = stderr(&o);
    assert!(!o.status.success());
    let want = format!("in (0, {}]", jkr_contact::engine::MAX_DT_OVER_TC);
    assert!(e.contains("dt_over_tc = 5") && e.contains(&want), "{e}");
    assert!(!e.contains("MAX_"), "{e}");
}
