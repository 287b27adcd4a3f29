//! Relaxation decay: internal E_kin / (N E_roll) per segment after a compression.
//! `cargo run --release -p aggregate-gen --example relax_debug -- N PHI C_V [seed]`
use aggregate_gen::{bcca, compress, relax_with_progress, CompressParams, Progress, RelaxParams};
use jkr_contact::Material;

struct Print(u64);
impl Progress for Print {
    fn start(&mut self, phase: &str, total: u64) {
        println!("start {phase} {total}");
    }
    fn update(&mut self, done: u64, status: &str) {
        self.0 += 1;
        if self.0.is_power_of_two() || self.0 % 50 == 0 {
            println!("{done} {status}");
        }
    }
    fn finish(&mut self, summary: &str) {
        println!("finish {summary}");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args[0].parse().unwrap();
    let phi: f64 = args[1].parse().unwrap();
    let cv: f64 = args[2].parse().unwrap();
    let seed: u64 = args.get(3).map_or(1, |s| s.parse().unwrap());
    let m = Material::ice();
    let agg = bcca(n, seed, &m).unwrap();
    let mut p = CompressParams::new(phi);
    p.strain_rate = cv;
    p.relax = None;
    let (out, _) = compress(&agg, &p).unwrap();
    let rp = RelaxParams {
        kinetic_tolerance: 1e-9,
        max_steps: 300_000,
        ..RelaxParams::default()
    };
    relax_with_progress(&out, &rp, &mut Print(0)).unwrap();
}
