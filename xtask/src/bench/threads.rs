//! `cargo xtask bench threads`: thread scaling of the engine (issue 19 §2). Runs the release
//! `jkr-contact bench` once over all thread counts (the same random aggregate at each) and
//! reports monomer-steps/s, the speed-up over one thread, whether every final state was
//! bit-identical, and the host's core count (docs/performance.md "Thread scaling").

use std::path::Path;
use std::process::Command;

use clap::Args;
use serde_json::{json, Value};

use super::engine::engine_json;
use super::stats::{finite_or_null, num_or_dash, print_json};

/// The speed-up the issue asks for at 16 threads on 137k monomers.
const TARGET_SPEEDUP_16: f64 = 12.0;

/// Options of `bench threads`.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct ThreadsArgs {
    /// Monomers of the random aggregate (the target size is 137000; the parallel
    /// neighbour search runs from 4096).
    #[arg(long, value_name = "N", default_value_t = 137_000,
          value_parser = clap::value_parser!(u64).range(2..=10_000_000))]
    pub monomers: u64,
    /// Comma-separated rayon thread counts, including 1 (the speed-ups' reference).
    #[arg(long, value_name = "T1,T2,...", default_value = "1,2,4,8,16",
          value_parser = parse_threads)]
    pub threads: ThreadCounts,
    /// Timed steps per thread count [default: 200, with --quick 50].
    #[arg(long, value_name = "S", value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: Option<u64>,
}

/// The thread counts of `bench threads`: distinct, each >= 1, one of them 1.
#[derive(Debug, Clone, PartialEq)]
pub struct ThreadCounts(pub Vec<usize>);

/// Most threads one count may ask for (a typo guard; rayon starts them all).
const MAX_THREADS: usize = 1024;

fn parse_threads(s: &str) -> Result<ThreadCounts, String> {
    let mut v = Vec::new();
    for x in s.split(',') {
        let t = x
            .trim()
            .parse::<usize>()
            .ok()
            .filter(|t| (1..=MAX_THREADS).contains(t))
            .ok_or_else(|| format!("{x:?}: allowed a thread count from 1 to {MAX_THREADS}"))?;
        if v.contains(&t) {
            return Err(format!("{t} threads given twice"));
        }
        v.push(t);
    }
    if !v.contains(&1) {
        return Err("include 1 thread: the speed-ups are over one thread".into());
    }
    Ok(ThreadCounts(v))
}

/// `jkr-contact bench` arguments: `steps` timed steps of a `monomers`-monomer aggregate at
/// each of `threads`, JSON output.
pub(crate) fn bench_args(monomers: u64, steps: u64, threads: &[usize]) -> Vec<String> {
    let list: Vec<String> = threads.iter().map(usize::to_string).collect();
    vec![
        "bench".into(),
        "--monomers".into(),
        monomers.to_string(),
        "--steps".into(),
        steps.to_string(),
        "--threads".into(),
        list.join(","),
        "--json".into(),
    ]
}

/// The cores of this machine (1 where unknown).
pub(crate) fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The thread counts of `threads` that exceed `cores` (oversubscribed: correct, not timed
/// fairly).
fn oversubscribed(threads: &[usize], cores: usize) -> Vec<usize> {
    threads.iter().copied().filter(|&t| t > cores).collect()
}

/// The scaling report from `jkr-contact bench`'s JSON `report` on a `cores`-core host.
pub(crate) fn summarize(report: &Value, cores: usize) -> Value {
    let runs = report["runs"].as_array().cloned().unwrap_or_default();
    let rate = |r: &Value| r["monomer_steps_per_s"].as_f64().unwrap_or(f64::NAN);
    let one = runs
        .iter()
        .find(|r| r["threads"].as_u64() == Some(1))
        .map_or(f64::NAN, rate);
    let rows: Vec<Value> = runs
        .iter()
        .map(|r| {
            let t = r["threads"].as_u64().unwrap_or(0) as usize;
            json!({
                "threads": t,
                "monomer_steps_per_s": finite_or_null(rate(r)),
                "median_chunk_monomer_steps_per_s":
                    finite_or_null(r["median_chunk_monomer_steps_per_s"].as_f64().unwrap_or(f64::NAN)),
                "speedup": finite_or_null(rate(r) / one),
                "oversubscribed": t > cores,
                "rebuilds": r["rebuilds"],
            })
        })
        .collect();
    json!({
        "monomers": report["monomers"],
        "steps": runs.first().map_or(Value::Null, |r| r["steps"].clone()),
        "cores": cores,
        "bit_identical": report["bit_identical"],
        "target_speedup_at_16_threads": TARGET_SPEEDUP_16,
        "runs": rows,
    })
}

/// Runs the thread-scaling measurement with the release binary `bin`; prints a table (or
/// JSON) and returns the JSON.
pub(crate) fn run(
    a: &ThreadsArgs,
    quick: bool,
    bin: &Path,
    json_out: bool,
) -> Result<Value, String> {
    let steps = a.steps.unwrap_or(if quick { 50 } else { 200 });
    let cores = cores();
    let over = oversubscribed(&a.threads.0, cores);
    if !over.is_empty() {
        eprintln!(
            "bench: warning: {over:?} threads exceed this machine's {cores} cores: those runs \
             check bit-identity, their speed-ups mean nothing"
        );
    }
    eprintln!(
        "bench: {} monomers, {steps} steps at {:?} threads",
        a.monomers, a.threads.0
    );
    let report = engine_json(
        Command::new(bin).args(bench_args(a.monomers, steps, &a.threads.0)),
        "bench",
    )?;
    let out = summarize(&report, cores);
    if json_out {
        print_json(&out)?;
    } else {
        print_table(&out);
    }
    if out["bit_identical"] != json!(true) {
        return Err("the final states differ between thread counts".into());
    }
    Ok(out)
}

fn print_table(out: &Value) {
    println!(
        "thread scaling: {} monomers, {} steps, {} cores on this machine",
        out["monomers"], out["steps"], out["cores"]
    );
    for r in out["runs"].as_array().into_iter().flatten() {
        let mark = if r["oversubscribed"] == json!(true) {
            "  (more threads than cores)"
        } else {
            ""
        };
        println!(
            "  threads {:>3}: {} monomer-steps/s (median 10-step chunk {}), speed-up {}{mark}",
            r["threads"],
            num_or_dash(&r["monomer_steps_per_s"], 0),
            num_or_dash(&r["median_chunk_monomer_steps_per_s"], 0),
            num_or_dash(&r["speedup"], 2),
        );
    }
    println!(
        "  final states bit-identical across thread counts: {}; target >= {TARGET_SPEEDUP_16}x \
         at 16 threads on 137000 monomers",
        out["bit_identical"]
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thread_lists_are_validated() {
        assert_eq!(
            parse_threads("1,2,4,8,16"),
            Ok(ThreadCounts(vec![1, 2, 4, 8, 16]))
        );
        assert_eq!(parse_threads("4, 1"), Ok(ThreadCounts(vec![4, 1])));
        for bad in ["", "0,1", "1,x", "1,,2", "1,2,2", "2,4", "1,-2", "1,1025"] {
            assert!(parse_threads(bad).is_err(), "{bad:?}");
        }
        assert!(parse_threads("2,4").unwrap_err().contains("include 1"));
    }

    #[test]
    fn bench_command_line() {
        assert_eq!(
            bench_args(4096, 30, &[1, 2, 4]).join(" "),
            "bench --monomers 4096 --steps 30 --threads 1,2,4 --json"
        );
    }

    #[test]
    fn speedups_are_over_one_thread_and_flag_oversubscription() {
        let report = json!({
            "monomers": 5000,
            "bit_identical": true,
            "runs": [
                {"threads": 2, "steps": 10, "monomer_steps_per_s": 3.0e6, "rebuilds": 0},
                {"threads": 1, "steps": 10, "monomer_steps_per_s": 2.0e6, "rebuilds": 0},
                {"threads": 4, "steps": 10, "monomer_steps_per_s": 2.5e6, "rebuilds": 1},
            ]
        });
        let s = summarize(&report, 2);
        let speedups: Vec<f64> = s["runs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["speedup"].as_f64().unwrap())
            .collect();
        assert_eq!(speedups, vec![1.5, 1.0, 1.25]);
        assert_eq!(s["runs"][2]["oversubscribed"], json!(true));
        assert_eq!(s["runs"][0]["oversubscribed"], json!(false));
        assert_eq!(
            (s["cores"].clone(), s["steps"].clone()),
            (json!(2), json!(10))
        );
        assert_eq!(oversubscribed(&[1, 2, 4, 16], 2), vec![4, 16]);
    }
}
