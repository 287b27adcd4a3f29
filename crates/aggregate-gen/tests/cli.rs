//! The `aggregate-gen` binary: every subcommand of issue 3 §7 end to end on tiny inputs, and
//! bad input (clear message, non-zero exit, nothing half-written).

use std::path::Path;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_aggregate-gen"))
}

fn run(args: &[&str], dir: &Path) -> Output {
    bin().args(args).current_dir(dir).output().unwrap()
}

fn ok(args: &[&str], dir: &Path) -> String {
    let out = run(args, dir);
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn fails(args: &[&str], dir: &Path) -> String {
    let out = run(args, dir);
    assert!(!out.status.success(), "{args:?} should fail");
    String::from_utf8(out.stderr).unwrap()
}

/// Nothing but the listed files in `dir` (no temp files left behind).
fn only_files(dir: &Path, names: &[&str]) {
    let mut found: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    found.sort();
    let mut want: Vec<String> = names.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(found, want);
}

#[test]
fn full_pipeline_on_a_tiny_aggregate() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    ok(
        &["bcca", "--monomers", "64", "--seed", "3", "--out", "b.json"],
        dir,
    );
    let info: serde_json::Value =
        serde_json::from_str(&ok(&["info", "--input", "b.json", "--json"], dir)).unwrap();
    for key in [
        "monomers",
        "contacts",
        "mean_coordination",
        "radius_of_gyration_cm",
        "characteristic_radius_cm",
        "filling_factor",
        "fractal_dimension",
    ] {
        assert!(info.get(key).is_some(), "info --json lacks {key}: {info}");
    }
    assert_eq!(info["monomers"], 64);
    assert_eq!(info["contacts"], 63);
    ok(
        &[
            "compress",
            "--input",
            "b.json",
            "--phi",
            "0.15",
            "--strain-rate",
            "1e-3",
            "--out",
            "c.json",
            "--pressure-csv",
            "p.csv",
        ],
        dir,
    );
    let info: serde_json::Value =
        serde_json::from_str(&ok(&["info", "--input", "c.json", "--json"], dir)).unwrap();
    assert!((info["filling_factor"].as_f64().unwrap() / 0.15 - 1.0).abs() < 1e-9);
    assert!(info.get("fractal_dimension").is_none());
    ok(&["carve", "--input", "c.json", "--out", "s.json"], dir);
    ok(
        &[
            "carve",
            "--input",
            "c.json",
            "--merge-eight",
            "--no-relax",
            "--out",
            "s8.json",
        ],
        dir,
    );
    ok(&["export-vtk", "--input", "s.json", "--out", "s.vtp"], dir);
    ok(
        &["export", "--input", "s.json", "--lammps-data", "s.data"],
        dir,
    );
    ok(
        &[
            "import",
            "--lammps-data",
            "s.data",
            "--material",
            "ice",
            "--contact-tolerance",
            "1e-6",
            "--out",
            "t.json",
        ],
        dir,
    );
    let table = ok(&["info", "--input", "t.json"], dir);
    assert!(table.contains("monomers"), "{table}");
    std::fs::write(dir.join("x.xyz"), "2\ndimer\nH 0 0 0\nH 2 0 0\n").unwrap();
    ok(
        &[
            "import",
            "--xyz",
            "x.xyz",
            "--xyz-unit",
            "r0",
            "--material",
            "silicate",
            "--out",
            "x.json",
        ],
        dir,
    );
    only_files(
        dir,
        &[
            "b.json", "c.json", "p.csv", "s.json", "s8.json", "s.vtp", "s.data", "t.json", "x.xyz",
            "x.json",
        ],
    );
}

#[test]
fn bad_input_fails_cleanly() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let e = fails(
        &[
            "bcca",
            "--monomers",
            "100",
            "--seed",
            "1",
            "--out",
            "b.json",
        ],
        dir,
    );
    assert!(e.contains("power of two") && e.contains("64 or 128"), "{e}");
    let e = fails(
        &[
            "bcca",
            "--monomers",
            "64",
            "--seed",
            "1",
            "--material",
            "cheese",
            "--out",
            "b.json",
        ],
        dir,
    );
    assert!(e.contains("unknown material"), "{e}");
    only_files(dir, &[]);

    ok(
        &["bcca", "--monomers", "32", "--seed", "1", "--out", "b.json"],
        dir,
    );
    for phi in ["--phi=0.8", "--phi=0", "--phi=-1"] {
        let e = fails(
            &["compress", "--input", "b.json", phi, "--out", "c.json"],
            dir,
        );
        assert!(e.contains("phi_max"), "{e}");
    }
    let e = fails(
        &[
            "compress", "--input", "b.json", "--phi", "1e-6", "--out", "c.json",
        ],
        dir,
    );
    assert!(e.contains("above the current filling factor"), "{e}");
    let e = fails(
        &[
            "compress",
            "--input",
            "b.json",
            "--phi",
            "0.1",
            "--box-motion",
            "sideways",
            "--out",
            "c.json",
        ],
        dir,
    );
    assert!(
        e.contains("sideways") && e.contains("moving-images") && e.contains("affine"),
        "{e}"
    );
    let e = fails(&["carve", "--input", "b.json", "--out", "s.json"], dir);
    assert!(e.contains("periodic"), "{e}");

    // Truncated, corrupted, wrong version, missing.
    let text = std::fs::read_to_string(dir.join("b.json")).unwrap();
    std::fs::write(dir.join("cut.json"), &text[..text.len() / 2]).unwrap();
    let e = fails(&["info", "--input", "cut.json"], dir);
    assert!(
        e.contains("cut.json") && e.contains("truncated or corrupted"),
        "{e}"
    );
    std::fs::write(
        dir.join("v9.json"),
        text.replacen("\"format_version\":1", "\"format_version\":9", 1),
    )
    .unwrap();
    let e = fails(&["info", "--input", "v9.json"], dir);
    assert!(e.contains("format version 9 is not supported"), "{e}");
    let e = fails(&["info", "--input", "nope.json"], dir);
    assert!(e.contains("nope.json"), "{e}");
    let e = fails(
        &[
            "import",
            "--xyz",
            "b.json",
            "--lammps-data",
            "b.json",
            "--material",
            "ice",
            "--out",
            "i.json",
        ],
        dir,
    );
    assert!(e.contains("cannot be used with"), "{e}");
    std::fs::write(
        dir.join("bad.data"),
        "title\n\n3 atoms\n\nAtoms # atomic\n\n",
    )
    .unwrap();
    let e = fails(
        &[
            "import",
            "--lammps-data",
            "bad.data",
            "--material",
            "ice",
            "--out",
            "i.json",
        ],
        dir,
    );
    assert!(e.contains("atom_style sphere"), "{e}");
    let e = fails(
        &[
            "import",
            "--lammps-data",
            "bad.data",
            "--order",
            "random",
            "--material",
            "ice",
            "--out",
            "i.json",
        ],
        dir,
    );
    assert!(
        e.contains("random") && e.contains("rcm") && e.contains("morton") && e.contains("file"),
        "{e}"
    );
    only_files(dir, &["b.json", "cut.json", "v9.json", "bad.data"]);
}

/// `info` into a pipe whose reader is gone before the first write (`... | head -c0`): exit 0,
/// no panic message (issue 21 §3).
#[test]
fn closed_stdout_exits_quietly() {
    let tmp = tempfile::tempdir().unwrap();
    ok(
        &["bcca", "--monomers", "16", "--seed", "1", "--out", "b.json"],
        tmp.path(),
    );
    for args in [
        &["info", "--input", "b.json"][..],
        &["info", "--input", "b.json", "--json"][..],
    ] {
        let mut child = bin()
            .args(args)
            .current_dir(tmp.path())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
    }
}

/// `b.json` (a 16-monomer BCCA) with `edit` applied to its JSON, written as `name`.
fn edited_bcca(dir: &Path, name: &str, edit: impl FnOnce(&mut serde_json::Value)) {
    if !dir.join("b.json").exists() {
        ok(
            &["bcca", "--monomers", "16", "--seed", "1", "--out", "b.json"],
            dir,
        );
    }
    let mut v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("b.json")).unwrap()).unwrap();
    edit(&mut v);
    std::fs::write(dir.join(name), serde_json::to_vec(&v).unwrap()).unwrap();
}

/// Loaders refuse what cannot be physical (issue 21 §3): no monomers, a duplicated or deeply
/// overlapping monomer, coordinates beyond 1e6 r0; each error names the file, value and range.
#[test]
fn info_refuses_unphysical_aggregates() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    edited_bcca(d, "empty.json", |v| {
        for k in [
            "positions_cm",
            "velocities_cm_s",
            "angular_velocities_rad_s",
            "contacts",
        ] {
            v[k] = serde_json::json!([]);
        }
        v["bcca_growth"] = serde_json::Value::Null;
    });
    let e = fails(&["info", "--input", "empty.json"], d);
    assert!(e.contains("empty.json") && e.contains("0 monomers"), "{e}");
    assert!(e.contains("at least 1"), "{e}");

    edited_bcca(d, "dup.json", |v| {
        v["positions_cm"][5] = v["positions_cm"][4].clone();
    });
    let e = fails(&["info", "--input", "dup.json"], d);
    assert!(
        e.contains("dup.json") && e.contains("monomers 4 and 5"),
        "{e}"
    );
    assert!(e.contains("20 delta_0") && !e.contains("MAX_"), "{e}");

    edited_bcca(d, "huge.json", |v| {
        v["positions_cm"][3][1] = serde_json::json!(1e300);
    });
    let e = fails(&["info", "--input", "huge.json"], d);
    assert!(
        e.contains("huge.json") && e.contains("positions_cm[3]"),
        "{e}"
    );
    assert!(e.contains("1e300") && e.contains("<= 1e1 cm"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    for name in ["empty.json", "dup.json", "huge.json"] {
        let e = fails(&["export-vtk", "--input", name, "--out", "x.vtp"], d);
        assert!(e.contains(name), "{e}");
    }
    assert!(!d.join("x.vtp").exists());
}

/// XYZ and LAMMPS files declaring 0 atoms, and XYZ coordinates that would overflow the
/// neighbour grid, are refused naming the file; nothing is written.
#[test]
fn import_refuses_empty_and_huge_inputs() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("zero.xyz"), "0\ncomment\n").unwrap();
    let e = fails(
        &[
            "import",
            "--xyz",
            "zero.xyz",
            "--material",
            "ice",
            "--out",
            "o.json",
        ],
        d,
    );
    assert!(e.contains("zero.xyz:1") && e.contains("0 monomers"), "{e}");
    std::fs::write(
        d.join("zero.data"),
        "# empty\n\n0 atoms\n1 atom types\n\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n",
    )
    .unwrap();
    let e = fails(
        &[
            "import",
            "--lammps-data",
            "zero.data",
            "--material",
            "ice",
            "--out",
            "o.json",
        ],
        d,
    );
    assert!(e.contains("zero.data") && e.contains("0 atoms"), "{e}");
    std::fs::write(d.join("huge.xyz"), "2\nc\nX 0 0 0\nX 1e300 0 0\n").unwrap();
    let e = fails(
        &[
            "import",
            "--xyz",
            "huge.xyz",
            "--material",
            "ice",
            "--out",
            "o.json",
        ],
        d,
    );
    assert!(e.contains("huge.xyz") && e.contains("1e300"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    std::fs::write(d.join("dup.xyz"), "2\nc\nX 0 0 0\nX 0 0 0\n").unwrap();
    let e = fails(
        &[
            "import",
            "--xyz",
            "dup.xyz",
            "--material",
            "ice",
            "--out",
            "o.json",
        ],
        d,
    );
    assert!(
        e.contains("dup.xyz") && e.contains("monomers 0 and 1"),
        "{e}"
    );
    assert!(!d.join("o.json").exists());
}
