//! Measures BCCA structure statistics over seeds (docs/validation.md, aggregate-gen section):
//! `cargo run --release -p aggregate-gen --example bcca_stats -- 16384 5`
use aggregate_gen::{bcca, fractal_fit};
use jkr_contact::Material;

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().map_or(16384, |s| s.parse().expect("N"));
    let seeds: u64 = args.next().map_or(5, |s| s.parse().expect("seeds"));
    let m = Material::ice();
    let r0 = m.r0_cm;
    println!("seed  N  a_g/r0  a_c/r0  D_f  k_f  tazaki_a_g/r0  wall_s");
    for seed in 0..seeds {
        let t = std::time::Instant::now();
        let agg = bcca(n, seed, &m).unwrap();
        let wall = t.elapsed().as_secs_f64();
        let info = agg.info();
        let fit = fractal_fit(agg.bcca_growth.as_ref().unwrap(), r0).unwrap();
        println!(
            "{seed} {n} {:.2} {:.2} {:.4} {:.3} {:.2} {wall:.3}",
            info.radius_of_gyration_cm / r0,
            info.characteristic_radius_cm / r0,
            fit.dimension,
            fit.prefactor,
            (n as f64 / 1.04).powf(1.0 / 1.9)
        );
    }
}
