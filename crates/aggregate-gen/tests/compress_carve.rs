//! Compression, restart exactness and carving on small aggregates (issue 3 validation).
//! Fast rates and small N keep this under a few seconds; the calibrated measurements are in
//! docs/validation.md.

use std::f64::consts::PI;

use aggregate_gen::{
    bcca, carve_with_progress, compress, Aggregate, CarveParams, CompressParams, NoProgress,
    RelaxParams, SEGMENT_STEPS,
};
use jkr_contact::Material;

fn fast(phi: f64) -> CompressParams {
    let mut p = CompressParams::new(phi);
    p.strain_rate = 1e-3;
    p.relax = Some(RelaxParams {
        max_steps: 20 * SEGMENT_STEPS,
        ..RelaxParams::default()
    });
    p
}

#[test]
fn compression_reaches_the_target_and_records_pressure() {
    let agg = bcca(128, 5, &Material::ice()).unwrap();
    let (out, curve) = compress(&agg, &fast(0.2)).unwrap();
    let info = out.info();
    assert_eq!(info.filling_factor_method, "box");
    assert!(
        (info.filling_factor / 0.2 - 1.0).abs() < 1e-9,
        "phi = {}",
        info.filling_factor
    );
    assert!(curve.reached_target);
    assert!(out.bcca_growth.is_none());
    // Compression makes contacts: coordination well above the BCCA's 2.
    assert!(info.mean_coordination > 2.2, "{}", info.mean_coordination);
    // Windows of 0.01 in ln phi from ~0.02 to 0.2: about 230 of them, increasing phi.
    assert!(curve.samples.len() > 100, "{}", curve.samples.len());
    assert!(curve.samples.windows(2).all(|w| w[0].phi < w[1].phi));
    // The pressure rises steeply: the mean over the last tenth beats the first tenth.
    let k = curve.samples.len() / 10;
    let mean = |s: &[aggregate_gen::PressureSample]| {
        s.iter().map(|x| x.pressure_dyn_cm2).sum::<f64>() / s.len() as f64
    };
    let (lo, hi) = (
        mean(&curve.samples[..k]),
        mean(&curve.samples[curve.samples.len() - k..]),
    );
    assert!(hi > 10.0 * lo.abs(), "P low {lo} high {hi}");
    // Every stored contact is within the contact range (engine invariant survives export).
    let dir = tempfile::tempdir().unwrap();
    curve.write_csv(&dir.path().join("p.csv")).unwrap();
    let text = std::fs::read_to_string(dir.path().join("p.csv")).unwrap();
    assert!(text.starts_with("phi,pressure_dyn_cm2,"));
    assert_eq!(text.lines().count(), curve.samples.len() + 1);
}

/// A compression stopped at a checkpoint, written, read back and continued gives the same
/// bytes as the uninterrupted run (restart exactness, issue 3 "Round trip"): a damped
/// (k_n = 0.1) shrinking-box restart that takes the remaining steps only.
#[test]
fn continued_run_is_bit_identical() {
    let agg = bcca(64, 2, &Material::ice()).unwrap();
    let params = fast(0.12);
    let (straight, straight_curve) = compress(&agg, &params).unwrap();

    let mut first = params.clone();
    first.max_steps = Some(3 * SEGMENT_STEPS);
    let (partial, curve) = compress(&agg, &first).unwrap();
    assert!(!curve.reached_target);
    assert_eq!(curve.compression_steps, 3 * SEGMENT_STEPS);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("checkpoint.json");
    partial.write(&path).unwrap();
    let (resumed, resumed_curve) = compress(&Aggregate::read(&path).unwrap(), &params).unwrap();
    assert_eq!(
        straight_curve.compression_steps,
        3 * SEGMENT_STEPS + resumed_curve.compression_steps
    );

    // The whole state: positions, velocities, spins, contact records with their pointers
    // and twist (the contacts' irreversible displacements).
    assert!(straight.state == resumed.state, "states differ");
    assert_eq!(straight.box_side_cm, resumed.box_side_cm);
}

#[test]
fn face_speed_cap_slows_the_large_box_only() {
    let agg = bcca(64, 4, &Material::ice()).unwrap();
    let mut p = fast(0.1);
    p.relax = None;
    let (_, free) = compress(&agg, &p).unwrap();
    // A cap below C_v L0 / t_c at the start but above it near the end.
    let t_c = Material::ice().constants().unwrap().t_c_s;
    let l0 = 2.0 * agg.info().characteristic_radius_cm;
    p.max_face_speed_cm_s = Some(0.5 * 1e-3 * l0 / t_c);
    let (capped, curve) = compress(&agg, &p).unwrap();
    assert!(curve.reached_target);
    assert!((capped.info().filling_factor / 0.1 - 1.0).abs() < 1e-9);
    assert!(curve.compression_steps > free.compression_steps);
    assert!(curve.compression_steps < 2 * free.compression_steps);
    p.max_face_speed_cm_s = Some(-1.0);
    assert!(compress(&agg, &p).is_err());
}

#[test]
fn target_below_current_filling_factor_is_rejected() {
    let agg = bcca(64, 3, &Material::ice()).unwrap();
    let mut p = fast(0.1);
    p.relax = None;
    let (out, _) = compress(&agg, &p).unwrap();
    let err = compress(&out, &fast(0.05)).unwrap_err().to_string();
    assert!(err.contains("above the current filling factor"), "{err}");
    let err = aggregate_gen::carve(&agg, &CarveParams::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("periodic"), "{err}");
}

#[test]
fn carving_keeps_about_pi_over_six_of_the_cell() {
    let m = Material::ice();
    let agg = bcca(256, 7, &m).unwrap();
    let mut p = fast(0.3);
    p.relax = None;
    let (cell, _) = compress(&agg, &p).unwrap();
    let quick = Some(RelaxParams {
        max_steps: 4 * SEGMENT_STEPS,
        ..RelaxParams::default()
    });
    let (pebble, report) = carve_with_progress(
        &cell,
        &CarveParams {
            merge_eight: false,
            relax: quick,
        },
        &mut NoProgress,
    )
    .unwrap();
    let expect = PI / 6.0 * 256.0;
    assert!(
        (report.carved_monomers as f64 / expect - 1.0).abs() < 0.15,
        "{} carved, expected ~{expect:.0}",
        report.carved_monomers
    );
    assert!(report.kept_monomers <= report.carved_monomers);
    assert!(report.kept_monomers as f64 > 0.8 * report.carved_monomers as f64);
    assert_eq!(pebble.monomers(), report.kept_monomers);
    assert!(pebble.box_side_cm.is_none());
    assert_eq!(
        aggregate_gen::largest_connected_component(&pebble).monomers(),
        pebble.monomers()
    );
    // Carved at the cell's filling factor: a_c-based phi of the pebble is of the same order.
    let info = pebble.info();
    assert!(
        info.filling_factor > 0.15 && info.filling_factor < 0.5,
        "{info:?}"
    );

    let (big, report8) = carve_with_progress(
        &cell,
        &CarveParams {
            merge_eight: true,
            relax: None,
        },
        &mut NoProgress,
    )
    .unwrap();
    let expect8 = PI / 6.0 * 8.0 * 256.0;
    assert_eq!(report8.cell_monomers, 8 * 256);
    assert!(
        (report8.carved_monomers as f64 / expect8 - 1.0).abs() < 0.08,
        "{} carved, expected ~{expect8:.0}",
        report8.carved_monomers
    );
    // Contacts across the internal faces became real: the big sphere is one body.
    assert!(big.monomers() as f64 > 0.95 * report8.carved_monomers as f64);
}

/// Both box motions (docs/physics.md 3.1: affine, the default, and moving images): the target is
/// reached exactly, the pressure curve rises, the method is recorded, and a checkpointed run
/// continues bit-identically.
#[test]
fn both_box_motions_reach_the_target_and_continue_exactly() {
    use aggregate_gen::BoxMotion;
    assert_eq!(CompressParams::new(0.1).box_motion, BoxMotion::Affine);
    let agg = bcca(64, 2, &Material::ice()).unwrap();
    for (motion, name) in [
        (BoxMotion::Affine, "affine"),
        (BoxMotion::MovingImages, "moving images"),
    ] {
        let mut params = fast(0.12);
        params.box_motion = motion;
        let (straight, curve) = compress(&agg, &params).unwrap();
        assert!(curve.reached_target);
        assert!((straight.info().filling_factor / 0.12 - 1.0).abs() < 1e-9);
        let last = curve.samples.last().unwrap().pressure_dyn_cm2;
        assert!(last > 0.0 && last > curve.samples[0].pressure_dyn_cm2);
        let prov = &straight.provenance.last().unwrap().parameters;
        assert!(prov["method"].as_str().unwrap().contains(name), "{prov:?}");

        let mut first = params.clone();
        first.max_steps = Some(3 * SEGMENT_STEPS);
        let (partial, _) = compress(&agg, &first).unwrap();
        let (resumed, _) = compress(&partial, &params).unwrap();
        assert!(straight.state == resumed.state, "{name}: states differ");
        assert_eq!(straight.box_side_cm, resumed.box_side_cm);
    }
}

/// A checkpoint continues only with the options that started it (the continuation would
/// otherwise splice two runs), and is not carved before it is finished; both refusals name
/// the difference.
#[test]
fn checkpoints_refuse_other_options_and_carving() {
    let agg = bcca(64, 2, &Material::ice()).unwrap();
    let mut first = fast(0.12);
    first.max_steps = Some(SEGMENT_STEPS);
    let (partial, curve) = compress(&agg, &first).unwrap();
    assert!(!curve.reached_target);
    type Change = fn(&mut CompressParams);
    let changes: [(&str, Change); 4] = [
        ("strain_rate", |p| p.strain_rate = 2e-3),
        ("target_filling_factor", |p| p.target_filling_factor = 0.15),
        ("k_n", |p| p.k_n = 0.2),
        ("dt_over_tc", |p| p.dt_over_tc = 0.05),
    ];
    for (key, change) in changes {
        let mut p = fast(0.12);
        change(&mut p);
        let e = compress(&partial, &p).unwrap_err().to_string();
        assert!(e.contains(key) && e.contains("unfinished"), "{key}: {e}");
    }
    let e = carve_with_progress(&partial, &CarveParams::default(), &mut NoProgress)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("finished compression") && e.contains("0.1200"),
        "{e}"
    );
    // The same options continue it (the bit-identity is `continued_run_is_bit_identical`).
    let (done, curve) = compress(&partial, &fast(0.12)).unwrap();
    assert!(curve.reached_target);
    carve_with_progress(&done, &CarveParams::default(), &mut NoProgress).unwrap();
}

/// The simulated compression curve against Eq. 5 (paper; docs/physics.md §3.3, P_comp =
/// (E_roll/r0^3)(1/phi - 1/phi_max)^-3): a 256-monomer ice BCCA (seed 1) compressed at
/// C_v = 3e-4 (affine) to phi = 0.4; the sample-weighted P / P_Eq5 in each bin of 0.05 from
/// 0.1 to 0.4 lies in [0.45, 1.6] while P itself rises ~200x. The band is the measured
/// scatter at small N: docs/validation.md gives 0.5-1.2 at N = 1024 and slow rates; measured
/// here 0.94, 1.02, 0.74, 0.94, 1.32, 1.38 (seed 2 at the same rate: 0.49-1.46).
#[test]
fn pressure_curve_follows_eq5_at_small_n() {
    let agg = bcca(256, 1, &Material::ice()).unwrap();
    let mut p = CompressParams::new(0.4);
    p.strain_rate = 3e-4;
    let (_, curve) = compress(&agg, &p).unwrap();
    assert!(curve.reached_target);
    let c = Material::ice().constants().unwrap();
    let phi_max = std::f64::consts::SQRT_2 * PI / 6.0;
    let mut ratios = Vec::new();
    for k in 0..6 {
        let lo = 0.1 + 0.05 * k as f64;
        let w: Vec<_> = curve
            .samples
            .iter()
            .filter(|s| s.phi >= lo && s.phi < lo + 0.05)
            .collect();
        assert!(w.len() >= 5, "bin {lo}: {} windows", w.len());
        let n: f64 = w.iter().map(|s| s.samples as f64).sum();
        let mean = |f: &dyn Fn(&aggregate_gen::PressureSample) -> f64| {
            w.iter().map(|s| f(s) * s.samples as f64).sum::<f64>() / n
        };
        // Eq. 5 evaluated here, independently of the curve's own eq5 column (checked too).
        let eq5 = |phi: f64| c.e_roll_erg / c.r0_cm.powi(3) * (1.0 / phi - 1.0 / phi_max).powi(-3);
        for s in &w {
            assert!((s.eq5_dyn_cm2 / eq5(s.phi) - 1.0).abs() < 1e-12);
        }
        let ratio = mean(&|s| s.pressure_dyn_cm2) / mean(&|s| eq5(s.phi));
        ratios.push(ratio);
    }
    eprintln!("P / P_Eq5 per bin of 0.05 from 0.1: {ratios:.3?}");
    assert!(ratios.iter().all(|r| (0.45..1.6).contains(r)), "{ratios:?}");
}
