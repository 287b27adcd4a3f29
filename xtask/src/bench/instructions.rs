//! `cargo xtask bench scaling --instructions`: instructions per monomer-step against the
//! monomer count under `valgrind --tool=callgrind`, the cost that the host's memory system and
//! load do not change (repeatable to a few parts in a thousand). Each code runs twice per size,
//! a few steps and ~2e6 monomer-steps more, and the difference counts, so loading and the
//! first pair search drop out.

use std::path::Path;
use std::process::Command;

use serde_json::{json, Value};

use super::data::ScalingInput;
use super::engine::{bench_args, on_path, DT_S};
use super::lammps::{input_file, lammps_args};
use super::stats::{max_over_min, num_or_dash, print_json};

/// How to get valgrind when it is missing.
pub(crate) const VALGRIND_HINT: &str = "valgrind not found (no `valgrind` on PATH): install \
     Debian's package with `apt-get update && apt-get install -y valgrind`";

/// Monomer-steps of the counted difference per size and code (~2.2e9 instructions of ours,
/// ~10 s under callgrind on the development VM).
const COUNTED_MONOMER_STEPS: usize = 2_000_000;

/// Steps of the shorter run of each pair: ours warms up 10 steps and then runs in 10-step
/// calls, so both runs hold whole calls.
const BASE_STEPS: u64 = 10;

/// The steps of the longer run's extra part for a system of `n` monomers: whole 10-step
/// calls, about [`COUNTED_MONOMER_STEPS`] monomer-steps, at least one call.
pub(crate) fn counted_steps(n: usize) -> u64 {
    ((COUNTED_MONOMER_STEPS / n.max(1)) as u64 / 10 * 10).max(10)
}

/// The total instruction count ("summary:" or "totals:" line) of a callgrind output file.
pub(crate) fn parse_callgrind_total(text: &str) -> Option<u64> {
    text.lines()
        .find_map(|l| {
            l.strip_prefix("summary:")
                .or_else(|| l.strip_prefix("totals:"))
        })
        .and_then(|x| x.split_whitespace().next())
        .and_then(|x| x.parse().ok())
}

/// Runs `args` (program first) under callgrind with its output file in `dir`; returns the
/// instructions counted and the program's stdout.
fn callgrind(
    valgrind: &Path,
    args: &[String],
    dir: &Path,
    tag: &str,
) -> Result<(u64, String), String> {
    let out_file = dir.join(format!("callgrind.{tag}.out"));
    let out = Command::new(valgrind)
        .current_dir(dir)
        .arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out_file.display()))
        .args(args)
        .output()
        .map_err(|e| format!("valgrind: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "valgrind {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .rev()
                .take(3)
                .collect::<Vec<_>>()
                .join(" / ")
        ));
    }
    let text =
        std::fs::read_to_string(&out_file).map_err(|e| format!("{}: {e}", out_file.display()))?;
    let total = parse_callgrind_total(&text)
        .ok_or_else(|| format!("{}: no instruction total", out_file.display()))?;
    Ok((total, String::from_utf8_lossy(&out.stdout).into_owned()))
}

/// The valgrind binary, or the install hint.
pub(crate) fn valgrind() -> Result<std::path::PathBuf, String> {
    on_path("valgrind").ok_or_else(|| VALGRIND_HINT.to_string())
}

/// Counts ours (1 thread) and LAMMPS (1 rank, when installed) on every input; prints a table
/// (or JSON) and returns the JSON.
pub(crate) fn run(
    inputs: &[ScalingInput],
    valgrind: &Path,
    bin: &Path,
    lmp: Option<&Path>,
    json_out: bool,
    wd: &Path,
) -> Result<Value, String> {
    let mut rows = Vec::new();
    for ScalingInput {
        data: d,
        state: st,
        monomers: m,
    } in inputs
    {
        let (m, extra) = (*m, counted_steps(*m));
        let ours = |steps: u64| -> Result<(u64, u64), String> {
            let mut args = vec![bin.display().to_string()];
            args.extend(bench_args(st, steps, 1));
            let (ir, out) = callgrind(valgrind, &args, wd, &format!("ours{m}.{steps}"))?;
            let v: Value =
                serde_json::from_str(&out).map_err(|e| format!("jkr-contact bench: {e}"))?;
            Ok((ir, v["runs"][0]["rebuilds"].as_u64().unwrap_or(0)))
        };
        eprintln!(
            "bench: {m} monomers: ours under callgrind ({BASE_STEPS} and {} steps)",
            BASE_STEPS + extra
        );
        let (ir0, rb0) = ours(BASE_STEPS)?;
        let (ir1, rb1) = ours(BASE_STEPS + extra)?;
        let ours_ipms = ir1.saturating_sub(ir0) as f64 / (extra as f64 * m as f64);
        let mut lmp_ipms = Value::Null;
        if let Some(lmp) = lmp {
            let run = |steps: u64| -> Result<u64, String> {
                let mut args = vec![lmp.display().to_string()];
                args.extend(lammps_args(&input_file(), d, steps));
                Ok(callgrind(valgrind, &args, wd, &format!("lammps{m}.{steps}"))?.0)
            };
            eprintln!("bench: {m} monomers: LAMMPS under callgrind");
            let (l0, l1) = (run(BASE_STEPS)?, run(BASE_STEPS + extra)?);
            lmp_ipms = json!(l1.saturating_sub(l0) as f64 / (extra as f64 * m as f64));
        }
        eprintln!("bench: {m} monomers: ours {ours_ipms:.1} instructions per monomer-step");
        rows.push(json!({
            "monomers": m,
            "counted_steps": extra,
            "ours_instructions_per_monomer_step": ours_ipms,
            "ours_rebuilds_in_counted_steps": rb1.saturating_sub(rb0),
            "lammps_instructions_per_monomer_step": lmp_ipms,
        }));
    }
    let spread = |key: &str| max_over_min(&rows, key);
    let out = json!({
        "scaling_instructions": rows,
        "ours_max_over_min": spread("ours_instructions_per_monomer_step"),
        "lammps_max_over_min": spread("lammps_instructions_per_monomer_step"),
        "target_max_over_min": 1.15,
        "dt_s": DT_S,
        "lammps": lmp.map(|p| p.display().to_string()),
    });
    if json_out {
        print_json(&out)?;
    } else {
        print_table(&out, &rows);
    }
    Ok(out)
}

fn print_table(out: &Value, rows: &[Value]) {
    println!(
        "instructions per monomer-step, 1 thread / 1 rank (callgrind, difference of two runs):"
    );
    for r in rows {
        let f = |key: &str| num_or_dash(&r[key], 1);
        println!(
            "  {:>8} monomers: ours {} ({} rebuilds in {} steps), LAMMPS {}",
            r["monomers"],
            f("ours_instructions_per_monomer_step"),
            r["ours_rebuilds_in_counted_steps"],
            r["counted_steps"],
            f("lammps_instructions_per_monomer_step")
        );
    }
    let g = |key: &str| num_or_dash(&out[key], 3);
    println!(
        "  largest / smallest: ours {}, LAMMPS {}; target <= 1.15",
        g("ours_max_over_min"),
        g("lammps_max_over_min")
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_callgrind_total() {
        // The header and the two total lines of a callgrind output file (valgrind 3.19+).
        let text = "version: 1\ncreator: callgrind-3.19.0\nevents: Ir\nsummary: 4338421317\n\
                    fn=main\n0 5\ntotals: 4338421317\n";
        assert_eq!(parse_callgrind_total(text), Some(4_338_421_317));
        assert_eq!(parse_callgrind_total("totals: 12\n"), Some(12));
        assert_eq!(parse_callgrind_total("events: Ir\n"), None);
    }

    #[test]
    fn counted_steps_are_whole_calls_of_about_two_million_monomer_steps() {
        // 2e6 / 2048 = 976 steps, rounded down to whole 10-step calls; 2e6 / 131072 = 15.3.
        assert_eq!(counted_steps(2000), 1000);
        assert_eq!(counted_steps(2048), 970);
        assert_eq!(counted_steps(131_072), 10);
        // Never fewer than one call, and whole calls always.
        for n in [1, 7, 3000, 64_000, 2_000_000] {
            let s = counted_steps(n);
            assert!(s >= 10 && s % 10 == 0, "{n}: {s}");
        }
    }
}
