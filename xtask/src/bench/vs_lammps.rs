//! `cargo xtask bench vs-lammps`: our engine and LAMMPS side by side on the same data file
//! (issue 8), alternating, several times, on this machine.
//!
//! Rates are monomer-steps per second of the timed loop only (LAMMPS "Loop time"; ours the
//! stepping after 10 warm-up steps); every ratio is taken between neighbouring runs, and the
//! median and min..max over the repetitions are printed, with the rates per CPU second (ours
//! from /proc/self/stat, LAMMPS from its "% CPU use") beside the wall-clock ones because on a
//! busy machine those mostly measure the scheduler. Ours also reports the median 10-step
//! chunk (`speedup_2t_chunk_median`, robust to a VM's stalled cores) and, after the
//! repetitions, 1 and 2 threads interleaved at random in one process
//! (`speedup_2t_in_process`, the steadiest two-thread figure on a shared host).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{json, Value};

use super::engine::{bench_args, engine_json, import_state, loadavg, DT_S};
use super::lammps::{Lammps, INSTALL_HINT};
use super::stats::{finite_or_null, median_json, median_spread, print_json, spread_json};

/// The side-by-side's settings (resolved from the command line).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Options {
    /// The LAMMPS data file both codes run.
    pub data: PathBuf,
    /// Timed steps per run.
    pub steps: u64,
    /// Alternating repetitions.
    pub reps: usize,
    /// Also run 2 threads / 2 ranks.
    pub two: bool,
}

/// One run of ours.
struct OursRun {
    /// Monomer-steps per wall second (the timed loop).
    rate: f64,
    /// Monomer-steps per CPU second.
    rate_per_cpu_s: f64,
    /// Median of the 10-step chunks' monomer-steps per wall second.
    chunk_median_rate: f64,
    /// Engine bytes per monomer.
    bytes_per_monomer: f64,
}

fn run_ours(bin: &Path, state: &Path, steps: u64, threads: usize) -> Result<OursRun, String> {
    let v = engine_json(
        Command::new(bin).args(bench_args(state, steps, threads)),
        "bench",
    )?;
    let run = &v["runs"][0];
    let get = |x: &Value| x.as_f64().unwrap_or(f64::NAN);
    let n = get(&v["monomers"]);
    Ok(OursRun {
        rate: get(&run["monomer_steps_per_s"]),
        rate_per_cpu_s: n * steps as f64 / get(&run["cpu_s"]),
        chunk_median_rate: get(&run["median_chunk_monomer_steps_per_s"]),
        bytes_per_monomer: get(&run["memory_bytes"]) / n,
    })
}

/// Every series the repetitions collect (monomer-steps per second, or their ratios).
#[derive(Default)]
struct Series {
    ours1: Vec<f64>,
    ours1_cpu: Vec<f64>,
    ours1_chunk: Vec<f64>,
    lmp1: Vec<f64>,
    lmp1_cpu: Vec<f64>,
    ratio1: Vec<f64>,
    ratio1_cpu: Vec<f64>,
    ours2: Vec<f64>,
    ours2_chunk: Vec<f64>,
    speed2: Vec<f64>,
    speed2_chunk: Vec<f64>,
    lmp2: Vec<f64>,
    ratio2: Vec<f64>,
    lmp_speed2: Vec<f64>,
    loads: Vec<f64>,
    bytes: f64,
    lmp_mem_mb: f64,
}

/// The alternating repetitions: ours 1 thread, LAMMPS 1 rank, ours 2 threads, LAMMPS 2 ranks.
fn repetitions(
    o: &Options,
    bin: &Path,
    state: &Path,
    lmp: Option<Lammps<'_>>,
    wd: &Path,
) -> Result<Series, String> {
    let mut s = Series {
        bytes: f64::NAN,
        lmp_mem_mb: f64::NAN,
        ..Series::default()
    };
    for rep in 0..o.reps {
        s.loads.push(loadavg());
        let one = run_ours(bin, state, o.steps, 1)?;
        let (r1, c1) = (one.rate, one.rate_per_cpu_s);
        s.bytes = one.bytes_per_monomer;
        s.ours1.push(r1);
        s.ours1_cpu.push(c1);
        s.ours1_chunk.push(one.chunk_median_rate);
        eprintln!("bench: rep {rep}: ours 1 thread {r1:.3e} monomer-steps/s");
        let mut l1 = f64::NAN;
        if let Some(l) = lmp {
            let r = l.run(1, &o.data, o.steps, wd)?;
            l1 = r.rate();
            s.lmp_mem_mb = r.mem_mb_per_rank;
            s.lmp1.push(l1);
            s.ratio1.push(r1 / l1);
            let l1c = l1 / (0.01 * r.cpu_pct);
            s.lmp1_cpu.push(l1c);
            s.ratio1_cpu.push(c1 / l1c);
            eprintln!(
                "bench: rep {rep}: LAMMPS 1 rank {l1:.3e} monomer-steps/s ({}% CPU)",
                r.cpu_pct
            );
        }
        if !o.two {
            continue;
        }
        let two = run_ours(bin, state, o.steps, 2)?;
        let r2 = two.rate;
        s.ours2.push(r2);
        s.speed2.push(r2 / r1);
        s.ours2_chunk.push(two.chunk_median_rate);
        s.speed2_chunk
            .push(two.chunk_median_rate / one.chunk_median_rate);
        eprintln!("bench: rep {rep}: ours 2 threads {r2:.3e} monomer-steps/s");
        if let Some(l) = lmp.filter(|l| l.mpirun.is_some()) {
            match l.run(2, &o.data, o.steps, wd) {
                Ok(r) => {
                    let l2 = r.rate();
                    s.lmp2.push(l2);
                    s.ratio2.push(r2 / l2);
                    s.lmp_speed2.push(l2 / l1);
                    eprintln!("bench: rep {rep}: LAMMPS 2 ranks {l2:.3e} monomer-steps/s");
                }
                Err(e) => eprintln!("bench: LAMMPS 2 ranks: {e}"),
            }
        }
    }
    Ok(s)
}

/// Runs the comparison; prints a table (or JSON) and returns the JSON summary.
pub(crate) fn run(
    o: &Options,
    bin: &Path,
    lmp: Option<Lammps<'_>>,
    json_out: bool,
) -> Result<Value, String> {
    let data = std::path::absolute(&o.data).unwrap_or_else(|_| o.data.clone());
    let o = &Options { data, ..o.clone() };
    let tdir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let state = tdir.path().join("state.json");
    let n = import_state(&o.data, &state)?;
    let s = repetitions(o, bin, &state, lmp, tdir.path())?;
    let in_process = if o.two {
        Some(in_process_threads(bin, &state, n, o.reps)?)
    } else {
        None
    };
    let lmp_bytes = s.lmp_mem_mb * 1048576.0 / n as f64;
    let out = json!({
        "ours_1t_msps": median_json(&s.ours1),
        "lammps_1r_msps": median_json(&s.lmp1),
        "ratio_1t": median_json(&s.ratio1),
        "ours_2t_msps": median_json(&s.ours2),
        "speedup_2t": median_json(&s.speed2),
        "bytes_per_monomer": finite_or_null(s.bytes),
        "ours_1t_msps_per_cpu_s": median_json(&s.ours1_cpu),
        "lammps_1r_msps_per_cpu_s": median_json(&s.lmp1_cpu),
        "ratio_1t_cpu": median_json(&s.ratio1_cpu),
        "lammps_2r_msps": median_json(&s.lmp2),
        "ratio_2t_vs_lammps_2r": median_json(&s.ratio2),
        "lammps_speedup_2r": median_json(&s.lmp_speed2),
        "ours_1t_chunk_median_msps": median_json(&s.ours1_chunk),
        "ours_2t_chunk_median_msps": median_json(&s.ours2_chunk),
        "speedup_2t_chunk_median": median_json(&s.speed2_chunk),
        "lammps_bytes_per_monomer": finite_or_null(lmp_bytes),
        "ours_1t_in_process_msps": in_process.as_ref().map(|p| p.msps[0]),
        "ours_2t_in_process_msps": in_process.as_ref().map(|p| p.msps[1]),
        "speedup_2t_in_process": in_process.as_ref().map(|p| p.speedup),
        "speedup_2t_in_process_lower_quartiles": in_process.as_ref().map(|p| p.speedup_q1),
        "detail": {
            "ours_1t_msps": spread_json(&s.ours1), "lammps_1r_msps": spread_json(&s.lmp1),
            "ratio_1t": spread_json(&s.ratio1),
            "ours_2t_msps": spread_json(&s.ours2), "speedup_2t": spread_json(&s.speed2),
            "ours_1t_msps_per_cpu_s": spread_json(&s.ours1_cpu),
            "lammps_1r_msps_per_cpu_s": spread_json(&s.lmp1_cpu),
            "ratio_1t_cpu": spread_json(&s.ratio1_cpu),
            "lammps_2r_msps": spread_json(&s.lmp2),
            "ratio_2t_vs_lammps_2r": spread_json(&s.ratio2),
            "ours_1t_chunk_median_msps": spread_json(&s.ours1_chunk),
            "ours_2t_chunk_median_msps": spread_json(&s.ours2_chunk),
            "speedup_2t_chunk_median": spread_json(&s.speed2_chunk),
            "loadavg_before_rep": s.loads,
            "in_process": in_process.as_ref().map(|p| p.report.clone()),
        },
        "monomers": n,
        "steps": o.steps,
        "reps": o.reps,
        "dt_s": DT_S,
        "data": o.data.display().to_string(),
        "lammps": lmp.map(|l| l.lmp.display().to_string()),
    });
    if json_out {
        print_json(&out)?;
    } else {
        print_table(o, n, &s, lmp.is_some(), in_process.as_ref(), lmp_bytes);
    }
    Ok(out)
}

fn print_table(
    o: &Options,
    n: usize,
    s: &Series,
    with_lammps: bool,
    in_process: Option<&InProcess>,
    lmp_bytes: f64,
) {
    let f = |v: &[f64]| {
        let (m, lo, hi) = median_spread(v);
        format!("{m:.3e} ({lo:.3e}..{hi:.3e})")
    };
    let g = |v: &[f64]| {
        let (m, lo, hi) = median_spread(v);
        format!("{m:.2} ({lo:.2}..{hi:.2})")
    };
    println!(
        "{n} monomers, {} steps, dt = {DT_S} s, {} alternating repetitions, load average {:?}",
        o.steps, o.reps, s.loads
    );
    println!("monomer-steps/s, median (min..max):");
    println!("  ours, 1 thread     {}", f(&s.ours1));
    if with_lammps {
        println!("  LAMMPS, 1 rank     {}", f(&s.lmp1));
        println!("  ratio 1t/1r        {}", g(&s.ratio1));
        println!(
            "  per CPU second: ours {}, LAMMPS {}, ratio {}",
            f(&s.ours1_cpu),
            f(&s.lmp1_cpu),
            g(&s.ratio1_cpu)
        );
    } else {
        println!("  LAMMPS             not run: {INSTALL_HINT}");
    }
    if o.two {
        println!("  ours, 2 threads    {}", f(&s.ours2));
        println!("  speed-up 2t/1t     {}", g(&s.speed2));
        println!(
            "  the same from the median 10-step chunk of each run (robust to the machine's \
             stalls): ours 1t {}, 2t {}, speed-up {}",
            f(&s.ours1_chunk),
            f(&s.ours2_chunk),
            g(&s.speed2_chunk)
        );
        if let Some(p) = in_process {
            println!(
                "  in one process, 1 and 2 threads alternating at random call by call: \
                 ours 1t {:.3e}, 2t {:.3e}, speed-up {:.2} (lower quartiles {:.2})",
                p.msps[0], p.msps[1], p.speedup, p.speedup_q1
            );
        }
        if !s.lmp2.is_empty() {
            println!("  LAMMPS, 2 ranks    {}", f(&s.lmp2));
            println!("  ratio 2t/2r        {}", g(&s.ratio2));
            println!("  LAMMPS 2r/1r       {}", g(&s.lmp_speed2));
        }
    }
    println!(
        "  ours bytes/monomer {:.0} (engine buffers incl. contacts)",
        s.bytes
    );
    if lmp_bytes.is_finite() {
        println!("  LAMMPS bytes/monomer {lmp_bytes:.0} (its per-rank memory estimate)");
    }
}

/// Our engine on one state at 1 and 2 threads in one process (`jkr-contact compare --threads
/// 1,2`): the two thread counts alternate at random call by call, so the host's drifting load
/// falls on both alike, where the separate runs scatter by +-20 % on a shared VM.
struct InProcess {
    /// Monomer-steps per second from the median call, 1 and 2 threads.
    msps: [f64; 2],
    /// Median one-thread call over median two-thread call.
    speedup: f64,
    /// The same from the lower quartiles (the least disturbed calls).
    speedup_q1: f64,
    /// The compare report.
    report: Value,
}

fn in_process_threads(
    bin: &Path,
    state: &Path,
    n: usize,
    reps: usize,
) -> Result<InProcess, String> {
    // Calls of ~10 steps of the whole state, 100 per repetition (~3 s each on a 16k file).
    let mut cmd = Command::new(bin);
    cmd.arg("compare")
        .arg("--state")
        .arg(state)
        .args(["--threads", "1,2", "--dt-s", &DT_S.to_string()])
        .args(["--calls", &(100 * reps.max(1)).to_string()])
        .args(["--monomer-steps-per-call", &(10 * n.max(1)).to_string()])
        .arg("--json");
    eprintln!("bench: ours at 1 and 2 threads interleaved in one process");
    let v = engine_json(&mut cmd, "compare")?;
    let get = |k: usize, key: &str| v["states"][k][key].as_f64().unwrap_or(f64::NAN);
    let (m1, m2) = (
        get(0, "median_ns_per_monomer_step"),
        get(1, "median_ns_per_monomer_step"),
    );
    let (q1, q2) = (
        get(0, "lower_quartile_ns_per_monomer_step"),
        get(1, "lower_quartile_ns_per_monomer_step"),
    );
    Ok(InProcess {
        msps: [1e9 / m1, 1e9 / m2],
        speedup: m1 / m2,
        speedup_q1: q1 / q2,
        report: v,
    })
}
