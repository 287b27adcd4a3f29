//! Compression-rate calibration (docs/validation.md, aggregate-gen section):
//! `cargo run --release -p aggregate-gen --example compress_calibration -- N SEED PHI OUTDIR RATE...`
//! writes OUTDIR/pressure_N{N}_s{SEED}_cv{RATE}_dt{DT}[_affine].csv and prints wall times.
//! Environment: `DT=0.1` (time step in t_c; default the engine's 0.05), `MOTION=affine`
//! (docs/physics.md 3.1 option B; default moving images).
use std::path::PathBuf;
use std::time::Instant;

use aggregate_gen::{bcca, compress, CompressParams};
use jkr_contact::engine::BoxMotion;
use jkr_contact::Material;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args[0].parse().expect("N");
    let seed: u64 = args[1].parse().expect("seed");
    let phi: f64 = args[2].parse().expect("phi");
    let dir = PathBuf::from(&args[3]);
    std::fs::create_dir_all(&dir).unwrap();
    let agg = bcca(n, seed, &Material::ice()).unwrap();
    // Optional time step: DT=0.1 in the environment (default: the engine's 0.05 t_c).
    let dt: Option<f64> = std::env::var("DT").ok().map(|s| s.parse().expect("DT"));
    let affine = std::env::var("MOTION").is_ok_and(|m| m == "affine");
    let tag = if affine { "_affine" } else { "" };
    for rate in &args[4..] {
        let cv: f64 = rate.parse().expect("rate");
        let mut p = CompressParams::new(phi);
        p.strain_rate = cv;
        if let Some(dt) = dt {
            p.dt_over_tc = dt;
        }
        if affine {
            p.box_motion = BoxMotion::Affine;
        }
        let t = Instant::now();
        let (out, curve) = compress(&agg, &p).unwrap();
        let wall = t.elapsed().as_secs_f64();
        curve
            .write_csv(&dir.join(format!(
                "pressure_N{n}_s{seed}_cv{rate}_dt{}{tag}.csv",
                p.dt_over_tc
            )))
            .unwrap();
        out.write(&dir.join(format!(
            "compressed_N{n}_s{seed}_cv{rate}_dt{}{tag}.json",
            p.dt_over_tc
        )))
        .unwrap();
        let info = out.info();
        println!(
            "N={n} seed={seed} C_v={cv:e} dt={} motion={:?} phi={:.5} steps={} relax_steps={} relax_converged={} wall_s={wall:.1} coordination={:.3}",
            p.dt_over_tc,
            p.box_motion,
            info.filling_factor,
            curve.compression_steps,
            curve.relax.map_or(0, |r| r.steps),
            curve.relax.is_some_and(|r| r.converged),
            info.mean_coordination
        );
    }
}
