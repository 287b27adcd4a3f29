//! Two-rate schedule (docs/validation.md, aggregate-gen): fast to PHI_SWITCH, then slow.
//! `cargo run --release -p aggregate-gen --example compress_schedule -- N SEED PHI_SWITCH CV_FAST CV_SLOW PHI OUT.csv`
use std::path::Path;
use std::time::Instant;

use aggregate_gen::{bcca, compress, CompressParams};
use jkr_contact::Material;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = a[0].parse().unwrap();
    let seed: u64 = a[1].parse().unwrap();
    let phi_switch: f64 = a[2].parse().unwrap();
    let (fast, slow): (f64, f64) = (a[3].parse().unwrap(), a[4].parse().unwrap());
    let phi: f64 = a[5].parse().unwrap();
    let t = Instant::now();
    let agg = bcca(n, seed, &Material::ice()).unwrap();
    let mut p = CompressParams::new(phi_switch);
    p.strain_rate = fast;
    p.relax = None;
    let (mid, c1) = compress(&agg, &p).unwrap();
    let mut p = CompressParams::new(phi);
    p.strain_rate = slow;
    let (_, mut c2) = compress(&mid, &p).unwrap();
    let mut samples = c1.samples.clone();
    samples.append(&mut c2.samples);
    c2.samples = samples;
    c2.write_csv(Path::new(&a[6])).unwrap();
    println!(
        "N={n} seed={seed} schedule {fast:e} to phi={phi_switch} then {slow:e} to {phi}: steps={}+{} wall_s={:.1}",
        c1.compression_steps,
        c2.compression_steps,
        t.elapsed().as_secs_f64()
    );
}
