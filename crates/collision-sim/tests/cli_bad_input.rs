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
