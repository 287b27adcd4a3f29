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
    check_pipeline_contents(dir);
}

/// The files of [`full_pipeline_on_a_tiny_aggregate`] hold what their commands promise
/// (counts, radii, round trips), each recomputed here from the files themselves.
fn check_pipeline_contents(dir: &Path) {
    use aggregate_gen::Aggregate;
    use glam::DVec3;
    let read = |name: &str| Aggregate::read(&dir.join(name)).unwrap();
    let (c, s, s8, t) = (
        read("c.json"),
        read("s.json"),
        read("s8.json"),
        read("t.json"),
    );
    let r0 = c.material.r0_cm;
    let l = c.box_side_cm.unwrap();
    let carve = |a: &Aggregate| a.provenance.last().unwrap().parameters.clone();
    // Carve: the sphere inscribed in the cell (radius L/2 about its centre, docs/physics.md
    // §5.4); every kept monomer is one of those inside, the outputs are open.
    let inside = |pos: &[DVec3], centre: DVec3, radius: f64| {
        pos.iter().filter(|x| x.distance(centre) <= radius).count()
    };
    let (p, p8) = (carve(&s), carve(&s8));
    assert_eq!(p["cell_monomers"], 64);
    assert_eq!(p["sphere_radius_cm"].as_f64(), Some(l / 2.0));
    let n_in = inside(&c.state.positions_cm, DVec3::splat(l / 2.0), l / 2.0);
    assert_eq!(p["carved_monomers"], n_in);
    assert_eq!(p["kept_monomers"], s.monomers());
    assert!(s.monomers() <= n_in && s.monomers() > 0 && s.box_side_cm.is_none());
    // The relaxed sphere stays within its radius (plus the relaxation's drift, < 2 r0) of
    // its centre of mass.
    let com = s.state.positions_cm.iter().sum::<DVec3>() / s.monomers() as f64;
    assert!(s
        .state
        .positions_cm
        .iter()
        .all(|x| x.distance(com) < l / 2.0 + 2.0 * r0));
    // Merge-eight: the 2 x 2 x 2 tiling (512 monomers) and the sphere of radius L about its
    // centre (L, L, L).
    let mut tiled = Vec::new();
    for k in 0..8 {
        let shift = DVec3::new((k & 1) as f64, ((k >> 1) & 1) as f64, (k >> 2) as f64) * l;
        tiled.extend(c.state.positions_cm.iter().map(|x| *x + shift));
    }
    assert_eq!(p8["cell_monomers"], 512);
    assert_eq!(p8["sphere_radius_cm"].as_f64(), Some(l));
    let n8 = inside(&tiled, DVec3::splat(l), l);
    assert_eq!(p8["carved_monomers"], n8);
    assert_eq!(p8["kept_monomers"], s8.monomers());
    assert!(s8.monomers() <= n8 && s8.monomers() > s.monomers());
    // Every stored contact is within the contact range 2 r0 + delta_c (a few 1e-3 r0).
    for a in [&s, &s8] {
        let x = &a.state.positions_cm;
        assert!(a
            .state
            .contacts
            .iter()
            .all(|k| x[k.i].distance(x[k.j]) < 2.01 * r0));
    }
    // export -> import (LAMMPS data, SI units, atoms renumbered by import): the same
    // monomers to 1e-12 r0 and the same contact pairs under the matching of positions.
    assert_eq!(t.monomers(), s.monomers());
    let perm: Vec<usize> = s
        .state
        .positions_cm
        .iter()
        .map(|x| {
            let (k, d) = t
                .state
                .positions_cm
                .iter()
                .map(|y| y.distance(*x))
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(d < 1e-12 * r0, "monomer at {x} moved by {d:e} cm");
            k
        })
        .collect();
    let pairs = |a: &Aggregate, map: &dyn Fn(usize) -> usize| {
        let mut v: Vec<(usize, usize)> = a
            .state
            .contacts
            .iter()
            .map(|k| (map(k.i).min(map(k.j)), map(k.i).max(map(k.j))))
            .collect();
        v.sort();
        v
    };
    assert_eq!(pairs(&s, &|i| perm[i]), pairs(&t, &|i| i));
    // export-vtk: one point per monomer, one line per contact.
    let vtp = std::fs::read_to_string(dir.join("s.vtp")).unwrap();
    assert!(
        vtp.contains(&format!("NumberOfPoints=\"{}\"", s.monomers())),
        "{vtp:.300}"
    );
    assert!(vtp.contains(&format!("NumberOfLines=\"{}\"", s.state.contacts.len())));
    // XYZ import in units of r0: a silicate dimer 2 r0 apart, one contact.
    let x = read("x.json");
    let d = x.state.positions_cm[0].distance(x.state.positions_cm[1]);
    assert!((d / (2.0 * x.material.r0_cm) - 1.0).abs() < 1e-12, "{d}");
    assert_eq!(x.state.contacts.len(), 1);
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
