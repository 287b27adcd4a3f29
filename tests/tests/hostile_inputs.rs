//! Issue 21, "Done when": hostile inputs to the five CLIs and `cargo xtask sweep`. Every case
//! either fails (non-zero exit, stderr naming the offending value) or succeeds with a checked
//! result; no case panics (exit 101 or "panicked at") and none leaves a partial file (the
//! case's folder and the shared fixtures are listed before and after).
//!
//! The binaries are the workspace's own, from the target folder of this test (built by
//! `cargo test --workspace`; run alone, `cargo build --bins` first).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// What a case must do.
enum Expect {
    /// Non-zero exit (not 101) with every string in stderr.
    Fail(&'static [&'static str]),
    /// Non-zero exit with every string in stderr, and the run's files kept in `{out}/r` with
    /// summary.json `"valid": false` (collision_sim::guards).
    Invalid(&'static [&'static str]),
    /// Exit 0; the check gets (stdout, case folder) and returns an error message or Ok.
    Ok(fn(&str, &Path) -> Result<(), String>),
}

struct Case {
    bin: &'static str,
    /// Arguments; `{fx}` is the fixtures folder, `{out}` the case's own folder.
    args: &'static [&'static str],
    expect: Expect,
}

const fn fail(
    bin: &'static str,
    args: &'static [&'static str],
    msg: &'static [&'static str],
) -> Case {
    Case {
        bin,
        args,
        expect: Expect::Fail(msg),
    }
}

const fn ok(
    bin: &'static str,
    args: &'static [&'static str],
    check: fn(&str, &Path) -> Result<(), String>,
) -> Case {
    Case {
        bin,
        args,
        expect: Expect::Ok(check),
    }
}

const JKR: &str = "jkr-contact";
const AGG: &str = "aggregate-gen";
const COL: &str = "collision-sim";
const CM: &str = "contact-model";
const COMET: &str = "comet67p";
const XT: &str = "xtask";

/// The folder holding the workspace's binaries: the target folder of this test, where
/// `cargo test --workspace` (what CI runs) builds every package's binaries. Run alone, this
/// test needs `cargo build --bins` first (a nested cargo build from here would rebuild the
/// dependencies with the test's environment, and the next `cargo test` again).
fn bin_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        // target/<profile>/deps/hostile_inputs-<hash> -> target/<profile>
        let exe = std::env::current_exe().expect("current exe");
        let dir = exe
            .parent()
            .and_then(Path::parent)
            .expect("target folder")
            .to_path_buf();
        for b in [JKR, AGG, COL, CM, COMET, XT] {
            assert!(
                dir.join(b).is_file(),
                "{} missing: run `cargo build --bins` (or `cargo test --workspace`) first",
                dir.join(b).display()
            );
        }
        dir
    })
}

/// Longest a case may take; a hang fails the case instead of the whole CI job.
const CASE_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(120);

fn run(bin: &str, args: &[String], cwd: &Path) -> std::process::Output {
    // Output to files, not pipes: a child blocked on a full pipe would look like a hang.
    let (out, err) = (tempfile::tempfile().unwrap(), tempfile::tempfile().unwrap());
    let mut child = Command::new(bin_dir().join(bin))
        .args(args)
        .current_dir(cwd)
        .env("RAYON_NUM_THREADS", "1")
        .stdout(out.try_clone().unwrap())
        .stderr(err.try_clone().unwrap())
        .spawn()
        .expect("binary runs");
    let t0 = std::time::Instant::now();
    let mut timed_out = false;
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if t0.elapsed() > CASE_TIMEOUT {
            child.kill().ok();
            timed_out = true;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    };
    let read = |mut f: std::fs::File| {
        use std::io::{Read, Seek};
        let mut v = Vec::new();
        f.rewind().unwrap();
        f.read_to_end(&mut v).unwrap();
        v
    };
    let mut stderr = read(err);
    if timed_out {
        stderr.extend_from_slice(b"\nTIMED OUT (hostile_inputs CASE_TIMEOUT)");
    }
    std::process::Output {
        status,
        stdout: read(out),
        stderr,
    }
}

/// Every file and folder under `dir`, relative, sorted.
fn listing(dir: &Path) -> BTreeSet<String> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeSet<String>) {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return;
        };
        for e in rd.flatten() {
            let p = e.path();
            out.insert(p.strip_prefix(base).unwrap().display().to_string());
            if p.is_dir() {
                walk(base, &p, out);
            }
        }
    }
    let mut out = BTreeSet::new();
    walk(dir, dir, &mut out);
    out
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

/// Shared input files: tiny pebbles, hostile aggregate, material, XYZ, LAMMPS and TOML files.
fn fixtures(fx: &Path) {
    let s = |v: &[&str]| {
        v.iter()
            .map(|x| x.replace("{fx}", &fx.display().to_string()))
            .collect::<Vec<_>>()
    };
    let must = |bin: &str, args: &[&str]| {
        let o = run(bin, &s(args), fx);
        assert!(
            o.status.success(),
            "fixture {bin} {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    must(
        COL,
        &[
            "test-pebble",
            "--radius-r0",
            "3",
            "--keep",
            "0.6",
            "--out",
            "{fx}/p.json",
        ],
    );
    must(
        AGG,
        &[
            "bcca",
            "--monomers",
            "512",
            "--seed",
            "1",
            "--out",
            "{fx}/bcca512.json",
        ],
    );
    must(
        AGG,
        &[
            "bcca",
            "--monomers",
            "64",
            "--seed",
            "2",
            "--out",
            "{fx}/bcca64.json",
        ],
    );
    let ice = r#"{"name":"ice","r0_cm":1e-5,"density_g_cm3":1.0,"surface_energy_erg_cm2":100.0,"poisson_ratio":0.25,"young_modulus_dyn_cm2":7e10,"xi_crit_cm":8e-8}"#;
    write(
        fx,
        "huge_r0.json",
        &ice.replace("\"r0_cm\":1e-5", "\"r0_cm\":1e300"),
    );
    write(
        fx,
        "neg_density.json",
        &ice.replace("\"density_g_cm3\":1.0", "\"density_g_cm3\":-1.0"),
    );
    write(
        fx,
        "extra_field.json",
        &ice.replace("}", ",\"colour\":\"blue\"}"),
    );
    write(fx, "garbage.json", "{ this is not json");
    write(fx, "empty.json", "");
    let p = std::fs::read_to_string(fx.join("p.json")).unwrap();
    write(fx, "truncated.json", &p[..p.len() / 2]);
    let mut v: serde_json::Value = serde_json::from_str(&p).unwrap();
    let mut zero = v.clone();
    for k in [
        "positions_cm",
        "velocities_cm_s",
        "angular_velocities_rad_s",
        "contacts",
    ] {
        zero[k] = serde_json::json!([]);
    }
    write(fx, "zero.json", &zero.to_string());
    let mut far = v.clone();
    far["positions_cm"][0] = serde_json::json!([1e30, 0.0, 0.0]);
    write(fx, "far.json", &far.to_string());
    let mut dup = v.clone();
    dup["positions_cm"][1] = dup["positions_cm"][0].clone();
    write(fx, "duplicate.json", &dup.to_string());
    let mut badc = v.clone();
    badc["contacts"][0]["j"] = serde_json::json!(100000);
    write(fx, "bad_contact.json", &badc.to_string());
    let mut ver = v.clone();
    ver["format_version"] = serde_json::json!(99);
    write(fx, "version.json", &ver.to_string());
    let mut fast = v.clone();
    fast["velocities_cm_s"][0] = serde_json::json!([1e6, 0.0, 0.0]);
    write(fx, "fast.json", &fast.to_string());
    let mut sil = v.clone();
    sil["material"]["name"] = serde_json::json!("silicate");
    sil["material"]["density_g_cm3"] = serde_json::json!(2.65);
    write(fx, "other_material.json", &sil.to_string());
    v["material"]["r0_cm"] = serde_json::json!(-1.0);
    write(fx, "bad_material_in_file.json", &v.to_string());
    write(fx, "zero.xyz", "0\nno atoms\n");
    write(fx, "garbage.xyz", "3\ncomment\nH 1 2\n");
    write(fx, "nan.xyz", "1\ncomment\nH nan 0 0\n");
    write(fx, "zero.data", "LAMMPS data\n\n0 atoms\n1 atom types\n\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms # sphere\n\n");
    write(
        fx,
        "data.csv",
        "material,phi_s,n_p,v0_cm_s,a_over_rp,n_con,r_p_cm,r0_cm\n",
    );
    write(
        fx,
        "bad_rows.csv",
        "material,phi_s,n_p,v0_cm_s,a_over_rp,n_con,r_p_cm,r0_cm\nice,abc,1,2,3,4,5,6\n",
    );
    write(fx, "params_garbage.json", "[1, 2");
    write(fx, "params_unknown.json", "{\"no_such_field\": 1}");
    let smoke = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../xtask/presets/smoke.toml"
    ))
    .unwrap();
    let toml = |name: &str, from: &str, to: &str| {
        assert!(smoke.contains(from), "{from}");
        write(fx, name, &smoke.replacen(from, to, 1));
    };
    toml("kn.toml", "k_n = 0.0", "k_n = 50.0");
    toml("kn_neg.toml", "k_n = 0.0", "k_n = -1.0");
    toml(
        "v0.toml",
        "v0_cm_s = [600.0, 2000.0]",
        "v0_cm_s = [600.0, 5e6]",
    );
    toml(
        "v0_neg.toml",
        "v0_cm_s = [600.0, 2000.0]",
        "v0_cm_s = [-600.0]",
    );
    toml("dt.toml", "dt_over_tc = 0.1 ", "dt_over_tc = 0.5 ");
    toml("phi.toml", "phi_s = [0.2]", "phi_s = [0.9]");
    toml("cells.toml", "cell_monomers = 256", "cell_monomers = 300");
    toml(
        "unknown_key.toml",
        "master_seed = 7",
        "master_seed = 7\ncolour = \"blue\"",
    );
    toml(
        "fitmat.toml",
        "materials = [\"ice\"]",
        "materials = [\"silicate\"]",
    );
    toml(
        "material.toml",
        "material = \"ice\"",
        "material = \"nosuch\"",
    );
    toml("name.toml", "name = \"smoke\"", "name = \"../../escape\"");
    toml("steps.toml", "max_steps = 6000", "max_steps = 0");
    write(fx, "broken.toml", "name = \"x\"\n[pebbles\n");
}

fn has(name: &'static str) -> impl Fn(&Path) -> Result<(), String> {
    move |dir| {
        dir.join(name)
            .is_file()
            .then_some(())
            .ok_or(format!("{name} missing"))
    }
}

fn json_field(stdout: &str, key: &str) -> Result<serde_json::Value, String> {
    let v: serde_json::Value =
        serde_json::from_str(stdout.trim()).map_err(|e| format!("stdout is not JSON: {e}"))?;
    v.get(key).cloned().ok_or(format!("no key {key}"))
}

/// Keys whose `null` means "not set" or "no such point", not a lost number: the comet
/// parameters' optional overrides and the phi_p where P_comp = P_c,p when the curves do not
/// cross (docs/comet67p.md).
const OPTIONAL_KEYS: &[&str] = &["r0_cm", "contact_c", "phi_p_p_comp_equals_p_cp"];

fn no_null(stdout: &str) -> Result<(), String> {
    fn walk(key: &str, v: &serde_json::Value, bad: &mut Vec<String>) {
        match v {
            serde_json::Value::Null if !OPTIONAL_KEYS.contains(&key) => bad.push(key.to_string()),
            serde_json::Value::Object(m) => m.iter().for_each(|(k, v)| walk(k, v, bad)),
            serde_json::Value::Array(a) => a.iter().for_each(|v| walk(key, v, bad)),
            _ => {}
        }
    }
    let v: serde_json::Value =
        serde_json::from_str(stdout.trim()).map_err(|e| format!("stdout is not JSON: {e}"))?;
    let mut bad = Vec::new();
    walk("", &v, &mut bad);
    bad.is_empty()
        .then_some(())
        .ok_or(format!("null in the JSON output at {bad:?}"))
}

#[rustfmt::skip]
fn cases() -> Vec<Case> {
    vec![
        // ---- jkr-contact ----
        ok(JKR, &["constants", "--material", "ice", "--json"], |o, _| {
            // t_c of ice from docs/physics.md §1.8: 1.9365e-10 s.
            let t = json_field(o, "t_c_s")?.as_f64().unwrap_or(0.0);
            no_null(o)?;
            ((t / 1.9365e-10 - 1.0).abs() < 1e-4).then_some(()).ok_or(format!("t_c {t}"))
        }),
        fail(JKR, &["constants", "--material", "nosuch"], &["unknown material 'nosuch'"]),
        fail(JKR, &["constants", "--material", "{fx}/missing.json"], &["missing.json", "No such file"]),
        fail(JKR, &["constants", "--material", "{fx}/huge_r0.json", "--json"], &["= inf", "derived constant"]),
        fail(JKR, &["constants", "--material", "{fx}/neg_density.json"], &["density_g_cm3 = -1"]),
        fail(JKR, &["constants", "--material", "{fx}/extra_field.json"], &["colour"]),
        fail(JKR, &["constants", "--material", "{fx}/garbage.json"], &["garbage.json"]),
        fail(JKR, &["constants", "--material", "{fx}/empty.json"], &["empty.json"]),
        fail(JKR, &["pair", "--material", "ice", "--v-rel-cm-s", "5e6"], &["v_rel_cm_s = 5000000", "1.0328e5"]),
        fail(JKR, &["pair", "--material", "ice", "--v-rel-cm-s", "700", "--k-n", "50"], &["k_n = 50", "1.6667"]),
        fail(JKR, &["pair", "--material", "ice", "--v-rel-cm-s", "700", "--k-n", "20"], &["k_n = 20"]),
        fail(JKR, &["pair", "--material", "ice", "--v-rel-cm-s", "-5"], &["-5"]),
        fail(JKR, &["pair", "--material", "ice", "--v-rel-cm-s", "nan"], &["NaN"]),
        fail(JKR, &["pair", "--material", "ice", "--v-rel-cm-s", "inf"], &["inf"]),
        fail(JKR, &["pair", "--material", "ice", "--v-rel-cm-s", "700", "--dt-over-tc", "0.5"], &["0.5"]),
        fail(JKR, &["pair", "--material", "ice", "--v-rel-cm-s", "700", "--impact-parameter-over-r0=-1"], &["impact_parameter_over_r0 = -1"]),
        fail(JKR, &["pair", "--material", "ice", "--v-rel-cm-s", "abc"], &["abc"]),
        ok(JKR, &["pair", "--material", "ice", "--v-rel-cm-s", "700", "--json"], |o, _| {
            // README: a 700 cm/s ice pair bounces at ~368 cm/s.
            let v = json_field(o, "v_rel_after_cm_s")?.as_f64().unwrap_or(0.0);
            (json_field(o, "outcome")? == "bounce" && (v - 368.1).abs() < 1.0).then_some(()).ok_or(format!("{v}"))
        }),
        fail(JKR, &["bench", "--monomers", "100", "--steps", "1", "--threads", "0"], &["--threads"]),
        fail(JKR, &["bench", "--state", "{fx}/missing.json", "--steps", "1"], &["missing.json"]),
        fail(JKR, &["bench", "--state", "{fx}/garbage.json", "--steps", "1"], &["garbage.json"]),
        fail(JKR, &["compare", "--state", "{fx}/missing.json"], &["missing.json"]),
        // ---- aggregate-gen ----
        fail(AGG, &["bcca", "--monomers", "100", "--seed", "1", "--out", "{out}/b.json"], &["100"]),
        fail(AGG, &["bcca", "--monomers", "0", "--seed", "1", "--out", "{out}/b.json"], &["0"]),
        fail(AGG, &["bcca", "--monomers", "64", "--seed", "1", "--material", "{fx}/huge_r0.json", "--out", "{out}/b.json"], &["inf"]),
        fail(AGG, &["bcca", "--monomers", "64", "--seed", "1", "--out", "{out}/no/such/dir/b.json"], &["b.json"]),
        ok(AGG, &["bcca", "--monomers", "8", "--seed", "3", "--out", "{out}/b.json"], |_, d| has("b.json")(d)),
        fail(AGG, &["info", "--input", "{fx}/missing.json"], &["missing.json"]),
        fail(AGG, &["info", "--input", "{fx}/empty.json"], &["empty.json"]),
        fail(AGG, &["info", "--input", "{fx}/garbage.json"], &["garbage.json"]),
        fail(AGG, &["info", "--input", "{fx}/truncated.json"], &["truncated.json"]),
        fail(AGG, &["info", "--input", "{fx}/zero.json"], &["0 monomers"]),
        fail(AGG, &["info", "--input", "{fx}/far.json"], &["1e30"]),
        fail(AGG, &["info", "--input", "{fx}/duplicate.json"], &["duplicate.json"]),
        fail(AGG, &["info", "--input", "{fx}/bad_contact.json"], &["100000"]),
        fail(AGG, &["info", "--input", "{fx}/version.json"], &["99"]),
        fail(AGG, &["info", "--input", "{fx}/bad_material_in_file.json"], &["r0_cm = -1"]),
        ok(AGG, &["info", "--input", "{fx}/bcca64.json", "--json"], |o, _| {
            // A BCCA of N monomers is a tree: N - 1 contacts.
            no_null(o)?;
            (json_field(o, "monomers")? == 64 && json_field(o, "contacts")? == 63).then_some(()).ok_or(o.to_string())
        }),
        fail(AGG, &["compress", "--input", "{fx}/bcca64.json", "--phi", "0.9", "--out", "{out}/c.json"], &["0.9"]),
        fail(AGG, &["compress", "--input", "{fx}/bcca64.json", "--phi", "0.2", "--k-n", "5", "--out", "{out}/c.json"], &["k_n = 5", "0.8333"]),
        fail(AGG, &["compress", "--input", "{fx}/bcca64.json", "--phi", "0.2", "--k-n=-1", "--out", "{out}/c.json"], &["k_n = -1"]),
        fail(AGG, &["compress", "--input", "{fx}/bcca64.json", "--phi", "0.2", "--dt-over-tc", "0.5", "--out", "{out}/c.json"], &["0.5"]),
        fail(AGG, &["compress", "--input", "{fx}/bcca64.json", "--phi", "0.2", "--strain-rate", "-1", "--out", "{out}/c.json"], &["-1"]),
        fail(AGG, &["compress", "--input", "{fx}/fast.json", "--phi", "0.2", "--out", "{out}/c.json"], &["monomer 0", "2000000"]),
        fail(AGG, &["compress", "--input", "{fx}/missing.json", "--phi", "0.2", "--out", "{out}/c.json"], &["missing.json"]),
        fail(AGG, &["carve", "--input", "{fx}/bcca64.json", "--out", "{out}/s.json"], &["periodic"]),
        fail(AGG, &["carve", "--input", "{fx}/zero.json", "--out", "{out}/s.json"], &["0 monomers"]),
        fail(AGG, &["relax", "--input", "{fx}/fast.json", "--out", "{out}/r.json"], &["monomer 0"]),
        fail(AGG, &["relax", "--input", "{fx}/bcca64.json", "--out", "{out}/r.json", "--tolerance=-1"], &["kinetic_tolerance", "-1"]),
        fail(AGG, &["relax", "--input", "{fx}/zero.json", "--out", "{out}/r.json"], &["0 monomers"]),
        ok(AGG, &["relax", "--input", "{fx}/bcca64.json", "--out", "{out}/r.json"], |_, d| {
            // The relaxed BCCA keeps its 64 monomers and holds contacts near delta_0: the energy
            // it can release drops below the collision warning (collision_sim::guards).
            let text = std::fs::read_to_string(d.join("r.json")).map_err(|e| e.to_string())?;
            let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
            (v["positions_cm"].as_array().map(Vec::len) == Some(64)).then_some(()).ok_or("monomers".into())
        }),
        fail(AGG, &["export-vtk", "--input", "{fx}/zero.json", "--out", "{out}/a.vtp"], &["0 monomers"]),
        fail(AGG, &["export", "--input", "{fx}/garbage.json", "--lammps-data", "{out}/a.data"], &["garbage.json"]),
        fail(AGG, &["import", "--xyz", "{fx}/zero.xyz", "--material", "ice", "--out", "{out}/a.json"], &["0"]),
        fail(AGG, &["import", "--xyz", "{fx}/garbage.xyz", "--material", "ice", "--out", "{out}/a.json"], &["garbage.xyz"]),
        fail(AGG, &["import", "--xyz", "{fx}/nan.xyz", "--material", "ice", "--out", "{out}/a.json"], &["nan.xyz"]),
        fail(AGG, &["import", "--lammps-data", "{fx}/zero.data", "--material", "ice", "--out", "{out}/a.json"], &["0 atoms"]),
        fail(AGG, &["import", "--xyz", "{fx}/missing.xyz", "--material", "ice", "--out", "{out}/a.json"], &["missing.xyz"]),
        fail(AGG, &["import", "--xyz", "{fx}/zero.xyz", "--material", "nosuch", "--out", "{out}/a.json"], &["nosuch"]),
        // ---- collision-sim ----
        fail(COL, &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "5e6", "--out", "{out}/r"], &["v0_cm_s = 5000000", "1.0328e5"]),
        fail(COL, &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "700", "--k-n", "50", "--out", "{out}/r"], &["k_n = 50", "1.6667"]),
        fail(COL, &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "700", "--k-n", "-1", "--out", "{out}/r"], &["k_n", "-1"]),
        fail(COL, &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "0", "--out", "{out}/r"], &["v0_cm_s = 0"]),
        fail(COL, &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "-3", "--out", "{out}/r"], &["v0_cm_s = -3"]),
        fail(COL, &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "nan", "--out", "{out}/r"], &["NaN"]),
        fail(COL, &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "100", "--dt-over-tc", "0.5", "--out", "{out}/r"], &["dt_over_tc = 0.5"]),
        fail(COL, &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "100", "--gap-over-r0", "5", "--out", "{out}/r"], &["gap_over_r0 = 5"]),
        fail(COL, &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "100", "--max-steps", "0", "--out", "{out}/r"], &["max_steps"]),
        fail(COL, &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "100", "--check-every-tc", "0", "--out", "{out}/r"], &["check_every_tc = 0"]),
        fail(COL, &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "100", "--settle-v-frac=-1", "--out", "{out}/r"], &["settle_v_rel_frac = -1"]),
        // Issue 21 §2: two bare 512-monomer BCCAs at 100 cm/s hold 52 E_roll above rest.
        fail(COL, &["run", "--pebble", "{fx}/bcca512.json", "--v0-cm-s", "100", "--out", "{out}/r"], &["not at rest", "51.98", "E_roll", "--allow-unrelaxed"]),
        fail(COL, &["run", "--pebble", "{fx}/fast.json", "--v0-cm-s", "100", "--out", "{out}/r"], &["monomer 0"]),
        fail(COL, &["run", "--pebble", "{fx}/missing.json", "--v0-cm-s", "100", "--out", "{out}/r"], &["missing.json"]),
        fail(COL, &["run", "--pebble", "{fx}/zero.json", "--v0-cm-s", "100", "--out", "{out}/r"], &["0 monomers"]),
        fail(COL, &["run", "--pebble", "{fx}/p.json", "--pebble-b", "{fx}/other_material.json", "--v0-cm-s", "100", "--out", "{out}/r"], &["different materials"]),
        fail(COL, &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "100", "--out", "{out}/r", "--write-scene", "{out}/no/dir/s.json"], &["s.json"]),
        fail(COL, &["test-pebble", "--radius-r0", "0.5", "--out", "{out}/t.json"], &["radius_r0 = 0.5"]),
        fail(COL, &["test-pebble", "--radius-r0", "3", "--keep", "0.1", "--out", "{out}/t.json"], &["keep = 0.1"]),
        fail(COL, &["test-pebble", "--radius-r0", "1e9", "--out", "{out}/t.json"], &["radius_r0 = 1000000000"]),
        ok(COL, &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "700", "--max-steps", "3000", "--out", "{out}/r", "--json"], |o, d| {
            // A touching collision with the ledger balanced (< 1e-2) is valid.
            has("r/summary.json")(d)?;
            (json_field(o, "valid")? == true && json_field(o, "energy_error")?.as_f64().unwrap_or(1.0) < 1e-2).then_some(()).ok_or(o.to_string())
        }),
        // Issue 21 §2: a ledger error of 12 % (dt = 0.3 t_c at 17 000 cm/s) and a step cap
        // before contact end as invalid runs, files kept.
        Case { bin: COL, args: &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "17000", "--dt-over-tc", "0.3", "--max-steps", "5000", "--out", "{out}/r"], expect: Expect::Invalid(&["energy-ledger error", "above the limit 1e-2"]) },
        Case { bin: COL, args: &["run", "--pebble", "{fx}/p.json", "--v0-cm-s", "700", "--max-steps", "10", "--out", "{out}/r"], expect: Expect::Invalid(&["step cap was reached before the pebbles touched"]) },
        // ---- contact-model ----
        ok(CM, &["--json", "contact", "--material", "ice", "--phi-s", "0.2", "--v0-cm-s", "600"], |o, _| no_null(o)),
        fail(CM, &["v0", "--material", "ice", "--phi-s", "0.2", "--a-over-rp", "1.5"], &["a_over_rp = 1.5"]),
        fail(CM, &["v0", "--material", "ice", "--phi-s", "0.9", "--a-over-rp", "0.5"], &["phi_s = 0.9"]),
        fail(CM, &["contact", "--material", "ice", "--phi-s", "0.2", "--v0-cm-s", "-1"], &["v0_cm_s = -1"]),
        fail(CM, &["contact", "--material", "ice", "--phi-s", "0.2", "--v0-cm-s", "nan"], &["NaN"]),
        fail(CM, &["contact", "--material", "ice", "--phi-s", "0", "--v0-cm-s", "100"], &["phi_s = 0"]),
        fail(CM, &["contact", "--material", "ice", "--phi-s", "0.2", "--v0-cm-s", "100", "--c", "-1"], &["c = -1"]),
        fail(CM, &["contact", "--material", "ice", "--phi-s", "0.2", "--v0-cm-s", "100", "--c-con", "0"], &["c_con = 0"]),
        fail(CM, &["contact", "--material", "nosuch", "--phi-s", "0.2", "--v0-cm-s", "100"], &["nosuch"]),
        fail(CM, &["contact", "--material", "{fx}/missing.json", "--phi-s", "0.2", "--v0-cm-s", "100"], &["missing.json", "No such file"]),
        fail(CM, &["contact", "--material", "{fx}/huge_r0.json", "--phi-s", "0.2", "--v0-cm-s", "100"], &["= inf", "derived constant"]),
        fail(CM, &["curve", "--material", "ice", "--phi-s", "0.2", "--v0-min", "1", "--v0-max", "100", "--points", "100000000"], &["100000000"]),
        fail(CM, &["curve", "--material", "ice", "--phi-s", "0.2", "--v0-min", "1", "--v0-max", "100", "--points", "1"], &["1"]),
        fail(CM, &["power-law", "--material", "ice", "--phi-s", "0.2", "--v0-cm-s", "0"], &["v0_cm_s = 0"]),
        fail(CM, &["fit", "--data", "{fx}/missing.csv", "--what", "c"], &["missing.csv"]),
        fail(CM, &["fit", "--data", "{fx}/data.csv", "--what", "c"], &["data.csv"]),
        fail(CM, &["fit", "--data", "{fx}/bad_rows.csv", "--what", "c"], &["bad_rows.csv", "line 2"]),
        fail(CM, &["fit", "--data", "{fx}/garbage.json", "--what", "c"], &["garbage.json"]),
        fail(CM, &["mc-error", "--n-par", "0"], &["0"]),
        fail(CM, &["synth", "--out", "{out}/no/dir/s.csv"], &["s.csv"]),
        // ---- comet67p ----
        ok(COMET, &["summary", "--json"], |o, _| no_null(o)),
        fail(COMET, &["--t-agg-min-pa=-1", "summary"], &["-1"]),
        fail(COMET, &["--bulk-density-g-cm3", "0", "summary"], &["bulk_density"]),
        fail(COMET, &["--diameter-km", "nan", "summary"], &["NaN"]),
        fail(COMET, &["--params", "{fx}/missing.json", "summary"], &["missing.json"]),
        fail(COMET, &["--params", "{fx}/params_garbage.json", "summary"], &["params_garbage.json"]),
        fail(COMET, &["--params", "{fx}/params_unknown.json", "summary"], &["no_such_field"]),
        fail(COMET, &["--ice-material", "{fx}/huge_r0.json", "summary"], &["= inf", "derived constant"]),
        fail(COMET, &["--r0-cm", "1e300", "summary"], &["= inf", "derived constant"]),
        fail(COMET, &["point", "--material", "ice", "--t-agg-pa", "1.5", "--phi-p", "0.9"], &["0.9"]),
        fail(COMET, &["table", "--material", "ice", "--t-agg-pa", "1.5", "--points", "100000000"], &["100000000"]),
        fail(COMET, &["figure", "--out", "{out}/no/dir/f.svg"], &["f.svg"]),
        // ---- cargo xtask sweep ----
        fail(XT, &["sweep", "--preset", "nosuch", "--out", "{out}/s"], &["nosuch"]),
        fail(XT, &["sweep", "--preset", "../../x", "--out", "{out}/s"], &["../../x"]),
        fail(XT, &["sweep", "--preset", "paper", "--out", "{out}/s"], &["--yes"]),
        fail(XT, &["sweep", "--preset", "{fx}/kn.toml", "--out", "{out}/s"], &["collision.k_n", "50"]),
        fail(XT, &["sweep", "--preset", "{fx}/kn_neg.toml", "--out", "{out}/s"], &["collision.k_n", "-1"]),
        fail(XT, &["sweep", "--preset", "{fx}/v0.toml", "--out", "{out}/s"], &["v0_cm_s", "5000000"]),
        fail(XT, &["sweep", "--preset", "{fx}/v0_neg.toml", "--out", "{out}/s"], &["v0_cm_s", "-600"]),
        fail(XT, &["sweep", "--preset", "{fx}/dt.toml", "--out", "{out}/s"], &["dt_over_tc", "0.5"]),
        fail(XT, &["sweep", "--preset", "{fx}/phi.toml", "--out", "{out}/s"], &["phi_s", "0.9"]),
        fail(XT, &["sweep", "--preset", "{fx}/cells.toml", "--out", "{out}/s"], &["cell_monomers", "300"]),
        fail(XT, &["sweep", "--preset", "{fx}/unknown_key.toml", "--out", "{out}/s"], &["colour"]),
        fail(XT, &["sweep", "--preset", "{fx}/fitmat.toml", "--out", "{out}/s"], &["silicate"]),
        fail(XT, &["sweep", "--preset", "{fx}/material.toml", "--out", "{out}/s"], &["nosuch"]),
        fail(XT, &["sweep", "--preset", "{fx}/name.toml", "--out", "{out}/s"], &["../../escape"]),
        fail(XT, &["sweep", "--preset", "{fx}/steps.toml", "--out", "{out}/s"], &["max_steps", "0"]),
        fail(XT, &["sweep", "--preset", "{fx}/broken.toml", "--out", "{out}/s"], &["broken.toml"]),
        fail(XT, &["sweep", "--preset", "smoke", "--shard", "0/2", "--out", "{out}/s"], &["0/2"]),
        fail(XT, &["sweep", "--preset", "smoke", "--shard", "3/2", "--out", "{out}/s"], &["3/2"]),
        fail(XT, &["sweep", "--preset", "smoke", "--shard", "abc", "--out", "{out}/s"], &["abc"]),
        fail(XT, &["sweep", "--merge", "--out", "{out}/s"], &["s"]),
        ok(XT, &["sweep", "--preset", "smoke", "--print-config"], |o, _| {
            o.contains("name = \"smoke\"").then_some(()).ok_or("no preset name in the printed config".into())
        }),
    ]
}

/// Names that only a half-finished write leaves: temporary and staging files.
fn partial(name: &str) -> bool {
    let base = name.rsplit('/').next().unwrap_or(name);
    base.starts_with('.') || base.contains(".tmp") || base.contains("staging")
}

#[test]
fn hostile_inputs_fail_cleanly_or_succeed_checked() {
    let root = tempfile::tempdir().unwrap();
    let fx = root.path().join("fx");
    std::fs::create_dir(&fx).unwrap();
    fixtures(&fx);
    let fx_before = listing(&fx);
    let cases = cases();
    assert!(cases.len() >= 80, "{} cases", cases.len());
    let mut problems = Vec::new();
    for (k, case) in cases.iter().enumerate() {
        let out = root.path().join(format!("case{k:03}"));
        std::fs::create_dir(&out).unwrap();
        let args: Vec<String> = case
            .args
            .iter()
            .map(|a| {
                a.replace("{fx}", &fx.display().to_string())
                    .replace("{out}", &out.display().to_string())
            })
            .collect();
        let before = listing(&out);
        let o = run(case.bin, &args, &out);
        let stderr = String::from_utf8_lossy(&o.stderr);
        let stdout = String::from_utf8_lossy(&o.stdout);
        let after = listing(&out);
        let what = format!("case {k}: {} {}", case.bin, case.args.join(" "));
        if o.status.code() == Some(101) || stderr.contains("panicked at") {
            problems.push(format!("{what}: PANIC\n{stderr}"));
            continue;
        }
        if let Some(p) = after.iter().find(|n| partial(n)) {
            problems.push(format!("{what}: partial file left: {p}"));
        }
        match &case.expect {
            Expect::Fail(msgs) => {
                if o.status.success() {
                    problems.push(format!("{what}: exit 0, expected a failure\n{stderr}"));
                } else if let Some(m) = msgs.iter().find(|m| !stderr.contains(*m)) {
                    problems.push(format!("{what}: stderr lacks {m:?}:\n{stderr}"));
                }
                if after != before {
                    let new: Vec<_> = after.difference(&before).collect();
                    problems.push(format!("{what}: a failed run left files: {new:?}"));
                }
            }
            Expect::Invalid(msgs) => {
                let summary =
                    std::fs::read_to_string(out.join("r/summary.json")).unwrap_or_default();
                let v: serde_json::Value = serde_json::from_str(&summary).unwrap_or_default();
                if o.status.success() {
                    problems.push(format!("{what}: exit 0, expected an invalid run\n{stderr}"));
                } else if let Some(m) = msgs.iter().find(|m| !stderr.contains(*m)) {
                    problems.push(format!("{what}: stderr lacks {m:?}:\n{stderr}"));
                } else if v["valid"] != false || !v["invalid_reason"].is_string() {
                    problems.push(format!(
                        "{what}: summary.json not marked invalid: {}",
                        &summary[..summary.len().min(300)]
                    ));
                }
            }
            Expect::Ok(check) => {
                if !o.status.success() {
                    problems.push(format!("{what}: failed\n{stderr}"));
                } else if let Err(e) = check(&stdout, &out) {
                    problems.push(format!("{what}: wrong result: {e}"));
                }
            }
        }
    }
    if listing(&fx) != fx_before {
        problems.push("the fixtures folder changed".into());
    }
    assert!(
        problems.is_empty(),
        "{} of {} cases wrong:\n{}",
        problems.len(),
        cases.len(),
        problems.join("\n\n")
    );
}
