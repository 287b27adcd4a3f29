//! `cargo xtask bench scaling`: ns per monomer-step against the monomer count, ours in one
//! process with all sizes interleaved (`jkr-contact compare`, so the host's drifting load falls
//! on every size alike) and LAMMPS on 1 rank alternating over the sizes, `--reps` times; and
//! the largest over the smallest cost of each (the target: within 15 %).

use std::path::Path;
use std::process::Command;

use serde_json::{json, Value};

use super::data::ScalingInput;
use super::engine::{engine_json, DT_S};
use super::lammps::Lammps;
use super::stats::{finite_or_null, max_over_min, median_spread, num_or_dash, print_json};

/// Monomer-steps of each LAMMPS run (at least 50 steps).
const LAMMPS_MONOMER_STEPS: usize = 8_000_000;

/// Runs the scaling measurement on `inputs`; prints a table (or JSON) and returns the JSON.
pub(crate) fn run(
    inputs: &[ScalingInput],
    reps: usize,
    bin: &Path,
    lmp: Option<Lammps<'_>>,
    json_out: bool,
    wd: &Path,
) -> Result<Value, String> {
    let monomers: Vec<usize> = inputs.iter().map(|x| x.monomers).collect();
    // Ours: ~10 steps of the largest system per call; 20 calls per size and repetition.
    let largest = monomers.iter().copied().max().unwrap_or(1);
    let mut cmd = Command::new(bin);
    cmd.arg("compare");
    for st in inputs.iter().map(|x| &x.state) {
        cmd.arg("--state").arg(st);
    }
    cmd.args(["--dt-s", &DT_S.to_string(), "--threads", "1"])
        .args(["--calls", &(20 * reps * inputs.len()).to_string()])
        .args(["--monomer-steps-per-call", &(10 * largest).to_string()])
        .arg("--json");
    eprintln!(
        "bench: ours, {} sizes interleaved in one process",
        inputs.len()
    );
    let v = engine_json(&mut cmd, "compare")?;
    let field = |k: usize, key: &str| v["states"][k][key].as_f64().unwrap_or(f64::NAN);
    let mut lmp_ns: Vec<Vec<f64>> = vec![Vec::new(); inputs.len()];
    if let Some(l) = lmp {
        for rep in 0..reps {
            for (k, d) in inputs.iter().map(|x| &x.data).enumerate() {
                let steps = lammps_steps(monomers[k]);
                let r = l.run(1, d, steps, wd)?;
                let ns = 1e9 / r.rate();
                eprintln!(
                    "bench: rep {rep}: LAMMPS {} monomers {ns:.1} ns/monomer-step",
                    r.atoms
                );
                lmp_ns[k].push(ns);
            }
        }
    }
    let rows: Vec<Value> = (0..inputs.len())
        .map(|k| {
            let (lmed, lmin, _) = median_spread(&lmp_ns[k]);
            json!({
                "monomers": monomers[k],
                "ours_median_ns_per_monomer_step": finite_or_null(field(k, "median_ns_per_monomer_step")),
                "ours_lower_quartile_ns_per_monomer_step": finite_or_null(field(k, "lower_quartile_ns_per_monomer_step")),
                "lammps_median_ns_per_monomer_step": finite_or_null(lmed),
                "lammps_min_ns_per_monomer_step": finite_or_null(lmin),
            })
        })
        .collect();
    let spread = |key: &str| max_over_min(&rows, key);
    let out = json!({
        "scaling": rows,
        "ours_max_over_min_median": spread("ours_median_ns_per_monomer_step"),
        "ours_max_over_min_lower_quartile": spread("ours_lower_quartile_ns_per_monomer_step"),
        "lammps_max_over_min_median": spread("lammps_median_ns_per_monomer_step"),
        "lammps_max_over_min_min": spread("lammps_min_ns_per_monomer_step"),
        "target_max_over_min": 1.15,
        "reps": reps,
        "dt_s": DT_S,
        "compare": v,
        "lammps": lmp.map(|l| l.lmp.display().to_string()),
    });
    if json_out {
        print_json(&out)?;
    } else {
        print_table(&out, &rows, reps);
    }
    Ok(out)
}

/// Steps of a LAMMPS run on `n` monomers: the same monomer-steps for every size.
pub(crate) fn lammps_steps(n: usize) -> u64 {
    (LAMMPS_MONOMER_STEPS / n.max(1)).max(50) as u64
}

fn print_table(out: &Value, rows: &[Value], reps: usize) {
    println!(
        "ns per monomer-step, 1 thread / 1 rank (ours: median and lower quartile of the \
         interleaved calls; LAMMPS: median and min of {reps} runs):"
    );
    for r in rows {
        let f = |key: &str| num_or_dash(&r[key], 1);
        println!(
            "  {:>8} monomers: ours {} ({}), LAMMPS {} ({})",
            r["monomers"],
            f("ours_median_ns_per_monomer_step"),
            f("ours_lower_quartile_ns_per_monomer_step"),
            f("lammps_median_ns_per_monomer_step"),
            f("lammps_min_ns_per_monomer_step")
        );
    }
    let g = |key: &str| num_or_dash(&out[key], 3);
    println!(
        "  largest / smallest cost: ours {} (lower quartiles {}), LAMMPS {} (mins {}); target <= 1.15",
        g("ours_max_over_min_median"),
        g("ours_max_over_min_lower_quartile"),
        g("lammps_max_over_min_median"),
        g("lammps_max_over_min_min")
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lammps_runs_hold_the_same_monomer_steps() {
        assert_eq!(lammps_steps(16_000), 500);
        assert_eq!(lammps_steps(2_000_000), 50);
    }
}
