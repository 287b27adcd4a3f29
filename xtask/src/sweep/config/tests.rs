//! The presets parse; bad values are reported with their key and line; what the hash covers.

use std::path::PathBuf;

use super::{ConfigSource, PRESETS};

fn src(text: &str) -> ConfigSource {
    ConfigSource {
        origin: "test.toml".into(),
        text: text.into(),
        base_dir: PathBuf::from("."),
    }
}

#[test]
fn presets_parse() {
    for (name, _) in PRESETS {
        let cfg = ConfigSource::locate(name).unwrap().parse();
        assert!(cfg.is_ok(), "{name}: {cfg:?}");
    }
}

#[test]
fn paper_preset_is_the_paper_grid() {
    let cfg = ConfigSource::locate("paper").unwrap().parse().unwrap();
    assert_eq!(cfg.pebbles.cell_monomers, 16384);
    assert!(cfg.pebbles.eight_cell);
    let names: Vec<_> = cfg
        .materials
        .iter()
        .map(|m| m.material.name.as_str())
        .collect();
    assert_eq!(names, ["ice", "silicate"]);
    for m in &cfg.materials {
        assert_eq!(m.phi_s, [0.1, 0.2, 0.3, 0.4]);
        assert_eq!(m.v0_cm_s, [6.0, 20.0, 60.0, 200.0, 600.0, 2000.0]);
    }
}

#[test]
fn unknown_preset_is_an_error() {
    let e = ConfigSource::locate("nonesuch").unwrap_err();
    assert!(e.to_string().contains("unknown preset 'nonesuch'"));
}

fn smoke_with(from: &str, to: &str) -> String {
    let text = PRESETS[0].1;
    assert!(text.contains(from), "smoke preset lacks {from}");
    text.replacen(from, to, 1)
}

#[test]
fn malformed_value_names_key_and_line() {
    let text = smoke_with("dt_over_tc = ", "dt_over_tc = \"fast\" # ");
    let e = src(&text).parse().unwrap_err().to_string();
    let line = text.lines().position(|l| l.contains("\"fast\"")).unwrap() + 1;
    assert!(e.contains(&format!("test.toml:{line}:")), "{e}");
    assert!(e.contains("key `collision.dt_over_tc`"), "{e}");
}

#[test]
fn unknown_key_is_named() {
    let text = smoke_with("[collision]", "[collision]\nv0_typo = 3");
    let e = src(&text).parse().unwrap_err().to_string();
    assert!(e.contains("v0_typo"), "{e}");
}

#[test]
fn empty_grid_is_an_error_with_line() {
    let text = smoke_with("v0_cm_s = [", "v0_cm_s = [] # [");
    let e = src(&text).parse().unwrap_err().to_string();
    assert!(e.contains("v0_cm_s") && e.contains("empty"), "{e}");
    let line = text
        .lines()
        .position(|l| l.contains("v0_cm_s = []"))
        .unwrap()
        + 1;
    assert!(e.contains(&format!(":{line}:")), "{e}");
}

#[test]
fn out_of_range_phi_is_an_error() {
    let text = smoke_with("phi_s = [", "phi_s = [0.9, ");
    let e = src(&text).parse().unwrap_err().to_string();
    assert!(e.contains("phi_s") && e.contains("0.9"), "{e}");
}

#[test]
fn non_power_of_two_cell_is_an_error() {
    let text = smoke_with("cell_monomers = ", "cell_monomers = 1000 # ");
    let e = src(&text).parse().unwrap_err().to_string();
    assert!(e.contains("power of two"), "{e}");
}

#[test]
fn box_motion_is_parsed_checked_and_hashed() {
    let a = ConfigSource::locate("smoke").unwrap().parse().unwrap();
    assert_eq!(
        a.pebbles.compression_box_motion,
        aggregate_gen::BoxMotion::Affine
    );
    let text = smoke_with(
        "compression_box_motion = \"affine\"",
        "compression_box_motion = \"moving_images\"",
    );
    let b = src(&text).parse().unwrap();
    assert_eq!(
        b.pebbles.compression_box_motion,
        aggregate_gen::BoxMotion::MovingImages
    );
    // Different physics: a sweep must not resume across the two.
    assert_ne!(a.numbers_hash(), b.numbers_hash());
    let text = smoke_with(
        "compression_box_motion = \"affine\"",
        "compression_box_motion = \"sideways\"",
    );
    let e = src(&text).parse().unwrap_err().to_string();
    assert!(
        e.contains("compression_box_motion") && e.contains("sideways") && e.contains("affine"),
        "{e}"
    );
}

#[test]
fn hash_ignores_fit_and_grid_lists_but_not_physics() {
    let a = ConfigSource::locate("smoke").unwrap().parse().unwrap();
    let mut b = a.clone();
    b.fit.fiducial_v0_min_cm_s = 1234.0;
    b.materials[0].v0_cm_s.push(1e4);
    assert_eq!(a.numbers_hash(), b.numbers_hash());
    b.collision.dt_over_tc *= 0.5;
    assert_ne!(a.numbers_hash(), b.numbers_hash());
}

#[test]
fn names_that_could_leave_the_output_folder_are_refused() {
    for bad in ["../../x", "a/b", ".hidden", "..", ""] {
        let text = smoke_with("name = \"smoke\"", &format!("name = {bad:?}"));
        let e = src(&text).parse().unwrap_err().to_string();
        assert!(
            e.contains("key `name`") && e.contains("folder names"),
            "{bad}: {e}"
        );
        assert!(e.contains("test.toml:4:"), "{e}");
    }
    // A material file whose name would escape points/ and pebbles/.
    let dir = tempfile::tempdir().unwrap();
    let mut m = jkr_contact::Material::ice();
    m.name = "../../evil".into();
    std::fs::write(
        dir.path().join("evil.json"),
        serde_json::to_string(&m).unwrap(),
    )
    .unwrap();
    let mut s = src(&smoke_with(
        "material = \"ice\"",
        "material = \"evil.json\"",
    ));
    s.base_dir = dir.path().to_path_buf();
    let e = s.parse().unwrap_err().to_string();
    assert!(
        e.contains("materials[0].material") && e.contains("../../evil"),
        "{e}"
    );
}

#[test]
fn time_steps_above_the_engine_limit_and_foreign_fit_materials_are_refused() {
    let max = jkr_contact::engine::MAX_DT_OVER_TC;
    let text = smoke_with("dt_over_tc = 0.1", "dt_over_tc = 0.4");
    let e = src(&text).parse().unwrap_err().to_string();
    assert!(
        e.contains("collision.dt_over_tc") && e.contains(&format!("<= {max}")),
        "{e}"
    );
    let text = smoke_with("[pebbles]\n", "[pebbles]\ndt_over_tc = 0.31\n");
    let e = src(&text).parse().unwrap_err().to_string();
    assert!(
        e.contains("pebbles.dt_over_tc") && e.contains(&format!("<= {max}")),
        "{e}"
    );
    let text = smoke_with("materials = [\"ice\"]", "materials = [\"silicate\"]");
    let e = src(&text).parse().unwrap_err().to_string();
    assert!(
        e.contains("fit.materials") && e.contains("'silicate' is not in the grid"),
        "{e}"
    );
}

/// `pebbles.realizations`: absent means 1 and leaves the hash of an old config unchanged (the
/// key is not serialised at 1); 2 changes it; 0 and values above the cap are refused with the
/// key, the value and the range.
#[test]
fn realizations_default_to_one_and_enter_the_hash() {
    let text = ConfigSource::locate("smoke").unwrap().text;
    assert!(
        !text.contains("realizations"),
        "the test needs a preset without the key"
    );
    let parse = |t: &str| src(t).parse();
    let a = parse(&text).unwrap();
    assert_eq!(a.pebbles.realizations, 1);
    let with = |k: &str| text.replace("[pebbles]\n", &format!("[pebbles]\nrealizations = {k}\n"));
    let one = parse(&with("1")).unwrap();
    assert_eq!(a.numbers_hash(), one.numbers_hash());
    let two = parse(&with("2")).unwrap();
    assert_eq!(two.pebbles.realizations, 2);
    assert_ne!(a.numbers_hash(), two.numbers_hash());
    for bad in ["0", "1001"] {
        let e = parse(&with(bad)).unwrap_err().to_string();
        assert!(e.contains("pebbles.realizations") && e.contains(bad), "{e}");
    }
}
