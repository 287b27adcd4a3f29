//! `cargo xtask bench --vs-lammps`: our engine and LAMMPS side by side on the same data file
//! (issue 8), alternating, several times, on this machine.
//!
//! The aggregate is `shared/bench/lammps/make_aggregate.py -n 16000 --migrate 0.5 --seed 1`
//! (generated once into `$TMPDIR/lmpbench/` unless `--data` names a file). LAMMPS runs
//! `shared/bench/lammps/in.aggregate` (JKR + linear-history sliding + sds rolling + sds
//! twisting, dt = 1e-12 s, normal damping eta_n = 1e8 1/s m_eff because its granular JKR
//! needs some damping model); ours runs the same monomers, velocities and dt with k_n = 0
//! (`jkr-contact bench --state`, release build), contacts where the spheres touch.
//! Rates are monomer-steps per second of the timed loop only (LAMMPS "Loop time"; ours the
//! stepping after 10 warm-up steps); every ratio is taken between neighbouring runs, and the
//! median and the min..max spread over the repetitions are printed. On a busy machine the
//! wall-clock rates mostly measure the scheduler; the rates per CPU second (ours from
//! /proc/self/stat, LAMMPS from its "% CPU use") are printed next to them. Ours also reports
//! the median over each run's 10-step chunks (`speedup_2t_chunk_median`): on a virtual machine
//! whose cores stall for milliseconds now and then, a two-thread run waits for the stalled
//! core, so its total rate measures the host's stalls as much as our code; the median chunk
//! is the undisturbed speed. LAMMPS reports only its loop total, so the ratios against it
//! stay on totals. After the repetitions, ours also runs 1 and 2 threads interleaved at random
//! call by call in one process (`jkr-contact compare --threads 1,2`,
//! `speedup_2t_in_process`): the steadiest figure of the two-thread speed-up on a shared host.
//!
//! Options after `--`: `--data FILE`, `--steps N` (default 1000, `--quick` 300),
//! `--reps N` (default 3, `--quick` 2), `--no-2t` (skip the two-thread / two-rank runs),
//! `--scaling N1,N2,...` (the cost per monomer-step against the monomer count instead: one
//! aggregate per size from the same generator, ours timed in one process with
//! `jkr-contact compare` (all sizes interleaved, so the host's load drifts over all of them
//! alike), LAMMPS on 1 rank alternating over the sizes, `--reps` times; the list is
//! 2000,4000,8000,16000,32000,64000,137000, whose largest file takes the generator ~20 min
//! without scipy; generated files are kept in `$TMPDIR/lmpbench/`; `--data`, `--steps` and
//! `--no-2t` do not apply), and with it `--instructions` (instructions per monomer-step
//! instead of time, under `valgrind --tool=callgrind`: the cost that the host's memory system
//! and load do not change, repeatable to a few parts in a thousand; each code runs twice per
//! size, a few steps and ~2e6 monomer-steps more, and the difference counts, so loading and
//! the first pair search drop out).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{json, Value};

use crate::bench::workspace_root;

/// How to get LAMMPS when `lmp` is missing.
pub const INSTALL_HINT: &str = "LAMMPS not found (no `lmp` on PATH): install Debian's package \
     with `apt-get update && apt-get install -y lammps` (it has pair_style granular), and \
     `openmpi-bin` for the two-rank run";

/// Time step of the comparison (s), as in in.aggregate.
pub const DT_S: f64 = 1e-12;

#[derive(Debug, Clone)]
struct Opts {
    data: Option<PathBuf>,
    steps: u64,
    reps: usize,
    two: bool,
    scaling: Option<Vec<usize>>,
    /// With `scaling`: count instructions (callgrind) instead of timing.
    instructions: bool,
}

/// Monomer counts allowed in `--scaling`.
const SCALING_RANGE: std::ops::RangeInclusive<usize> = 100..=2_000_000;

fn parse_opts(quick: bool, extra: &[String]) -> Result<Opts, String> {
    let mut o = Opts {
        data: None,
        steps: if quick { 300 } else { 1000 },
        reps: if quick { 2 } else { 3 },
        two: true,
        scaling: None,
        instructions: false,
    };
    let mut it = extra.iter();
    while let Some(a) = it.next() {
        let mut val = |name: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{name} needs a value"))
        };
        match a.as_str() {
            "--data" => o.data = Some(PathBuf::from(val("--data")?)),
            "--steps" => {
                o.steps = val("--steps")?
                    .parse()
                    .map_err(|_| "--steps: allowed a count >= 1".to_string())?
            }
            "--reps" => {
                o.reps = val("--reps")?
                    .parse()
                    .map_err(|_| "--reps: allowed a count >= 1".to_string())?
            }
            "--no-2t" => o.two = false,
            "--instructions" => o.instructions = true,
            "--scaling" => {
                let list = val("--scaling")?;
                let sizes = list
                    .split(',')
                    .map(|x| x.trim().parse::<usize>().ok().filter(|n| SCALING_RANGE.contains(n)))
                    .collect::<Option<Vec<_>>>()
                    .filter(|v| v.len() >= 2)
                    .ok_or_else(|| {
                        format!(
                            "--scaling {list}: allowed a comma-separated list of two or more \
                             monomer counts in {}..={}",
                            SCALING_RANGE.start(),
                            SCALING_RANGE.end()
                        )
                    })?;
                o.scaling = Some(sizes);
            }
            other => {
                return Err(format!(
                    "--vs-lammps: unknown option {other} (allowed: --data FILE, --steps N, --reps N, --no-2t, --scaling N1,N2,..., --instructions)"
                ))
            }
        }
    }
    if o.instructions && o.scaling.is_none() {
        return Err("--instructions: allowed only with --scaling N1,N2,...".into());
    }
    if o.steps == 0 || o.reps == 0 {
        return Err("--steps and --reps: allowed counts >= 1".into());
    }
    Ok(o)
}

fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

fn loadavg() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse().ok()))
        .unwrap_or(f64::NAN)
}

/// Median and (min, max) of a non-empty list.
pub fn median_spread(v: &[f64]) -> (f64, f64, f64) {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let med = crate::stats::median(&mut s);
    (med, s[0], s[s.len() - 1])
}

/// One LAMMPS run's parsed summary.
#[derive(Debug, Clone, Default)]
pub struct LammpsRun {
    /// Loop time (s).
    pub loop_s: f64,
    /// Steps.
    pub steps: u64,
    /// Atoms.
    pub atoms: u64,
    /// LAMMPS' own "% CPU use".
    pub cpu_pct: f64,
    /// "Per MPI rank memory allocation" max (MB).
    pub mem_mb_per_rank: f64,
}

/// Parses LAMMPS' screen output.
pub fn parse_lammps(out: &str) -> Option<LammpsRun> {
    let mut r = LammpsRun::default();
    let line = out.lines().find(|l| l.starts_with("Loop time of "))?;
    // Loop time of T on P procs for S steps with N atoms
    let w: Vec<&str> = line.split_whitespace().collect();
    r.loop_s = w.get(3)?.parse().ok()?;
    r.steps = w.get(8)?.parse().ok()?;
    r.atoms = w.get(11)?.parse().ok()?;
    if let Some(l) = out.lines().find(|l| l.contains("% CPU use")) {
        r.cpu_pct = l
            .split('%')
            .next()
            .and_then(|x| x.trim().parse().ok())
            .unwrap_or(f64::NAN);
    }
    if let Some(l) = out
        .lines()
        .find(|l| l.contains("Per MPI rank memory allocation"))
    {
        // ... = min | avg | max Mbytes
        r.mem_mb_per_rank = l
            .rsplit('|')
            .next()
            .and_then(|x| x.split_whitespace().next())
            .and_then(|x| x.parse().ok())
            .unwrap_or(f64::NAN);
    }
    Some(r)
}

/// LAMMPS' arguments for `steps` steps of in.aggregate (`input`) on `data`, no log file.
fn lammps_args(input: &Path, data: &Path, steps: u64) -> Vec<String> {
    let steps = steps.to_string();
    [
        "-in",
        &input.display().to_string(),
        "-var",
        "data",
        &data.display().to_string(),
        "-var",
        "nsteps",
        &steps,
        "-var",
        "thermoN",
        &steps,
        "-log",
        "none",
    ]
    .map(String::from)
    .to_vec()
}

/// `jkr-contact bench` arguments for `steps` timed steps of `state` at the comparison's time
/// step on `threads` threads, JSON output.
fn bench_args(state: &Path, steps: u64, threads: usize) -> Vec<String> {
    [
        "bench",
        "--state",
        &state.display().to_string(),
        "--dt-s",
        &DT_S.to_string(),
        "--steps",
        &steps.to_string(),
        "--threads",
        &threads.to_string(),
        "--json",
    ]
    .map(String::from)
    .to_vec()
}

fn run_lammps(
    lmp: &Path,
    mpirun: Option<&Path>,
    np: usize,
    input: &Path,
    data: &Path,
    steps: u64,
    wd: &Path,
) -> Result<LammpsRun, String> {
    let mut cmd = match (np, mpirun) {
        (1, _) => Command::new(lmp),
        (_, Some(m)) => {
            let mut c = Command::new(m);
            c.args(["--allow-run-as-root", "-np", &np.to_string()])
                .arg(lmp);
            c
        }
        (_, None) => return Err("mpirun not found".into()),
    };
    cmd.current_dir(wd).args(lammps_args(input, data, steps));
    let out = cmd.output().map_err(|e| format!("lmp: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(format!(
            "lmp (np {np}) failed: {}",
            text.lines().rev().take(5).collect::<Vec<_>>().join(" / ")
        ));
    }
    parse_lammps(&text).ok_or_else(|| "lmp: no 'Loop time' line in its output".to_string())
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

/// Runs a `jkr-contact` command (`sub`: its subcommand, for the messages) and parses its JSON
/// output.
fn engine_json(cmd: &mut Command, sub: &str) -> Result<Value, String> {
    let out = cmd
        .output()
        .map_err(|e| format!("{}: {e}", cmd.get_program().to_string_lossy()))?;
    if !out.status.success() {
        return Err(format!(
            "jkr-contact {sub} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    serde_json::from_slice(&out.stdout)
        .map_err(|e| format!("jkr-contact {sub}: output is not JSON: {e}"))
}

fn run_ours(bin: &Path, state: &Path, steps: u64, threads: usize) -> Result<OursRun, String> {
    let v = engine_json(
        Command::new(bin).args(bench_args(state, steps, threads)),
        "bench",
    )?;
    let run = &v["runs"][0];
    let rate = run["monomer_steps_per_s"].as_f64().unwrap_or(f64::NAN);
    let n = v["monomers"].as_f64().unwrap_or(f64::NAN);
    let bytes = run["memory_bytes"].as_f64().unwrap_or(f64::NAN);
    let cpu = run["cpu_s"].as_f64().unwrap_or(f64::NAN);
    Ok(OursRun {
        rate,
        rate_per_cpu_s: n * steps as f64 / cpu,
        chunk_median_rate: run["median_chunk_monomer_steps_per_s"]
            .as_f64()
            .unwrap_or(f64::NAN),
        bytes_per_monomer: bytes / n,
    })
}

fn data_file(o: &Opts, bench_dir: &Path, work: &Path) -> Result<PathBuf, String> {
    match &o.data {
        Some(d) => Ok(d.clone()),
        None => generated_data_file(16000, bench_dir, work),
    }
}

/// The benchmark generator's aggregate of `n` monomers (`make_aggregate.py -n N --migrate
/// 0.5 --seed 1`), generated into `work` unless it is there already.
fn generated_data_file(n: usize, bench_dir: &Path, work: &Path) -> Result<PathBuf, String> {
    let name = if n == 16000 {
        "data.agg16k".to_string()
    } else {
        format!("data.agg{n}")
    };
    let d = work.join(name);
    if d.is_file() {
        return Ok(d);
    }
    std::fs::create_dir_all(work).map_err(|e| format!("{}: {e}", work.display()))?;
    let script = bench_dir.join("make_aggregate.py");
    eprintln!(
        "bench: generating {} ({} -n {n} --migrate 0.5 --seed 1)",
        d.display(),
        script.display()
    );
    // Into a temporary name first: an interrupted generation leaves no file that looks done.
    let part = d.with_extension("part");
    let st = Command::new("python3")
        .arg(&script)
        .args([
            "-n",
            &n.to_string(),
            "--migrate",
            "0.5",
            "--seed",
            "1",
            "-o",
        ])
        .arg(&part)
        .status()
        .map_err(|e| format!("python3: {e}"))?;
    if !st.success() {
        return Err(format!("{} failed", script.display()));
    }
    std::fs::rename(&part, &d).map_err(|e| format!("{}: {e}", d.display()))?;
    Ok(d)
}

/// Builds `jkr-contact` (release) and returns the binary's path.
fn engine_binary(root: &Path) -> Result<PathBuf, String> {
    eprintln!("bench: building jkr-contact (release)");
    let st = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .current_dir(root)
        .args([
            "build",
            "--release",
            "-p",
            "jkr-contact",
            "--bin",
            "jkr-contact",
        ])
        .status()
        .map_err(|e| format!("cargo build: {e}"))?;
    if !st.success() {
        return Err("jkr-contact release build failed".into());
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    Ok(target.join("release").join("jkr-contact"))
}

/// The engine state of a LAMMPS data file (aggregate-gen's import: the same monomers,
/// velocities and spins, contacts where the spheres touch, RCM numbering), written to
/// `out`; returns its monomer count.
fn import_state(data: &Path, out: &Path) -> Result<usize, String> {
    let agg = aggregate_gen::read_lammps_data(
        data,
        &jkr_contact::Material::ice(),
        &aggregate_gen::ImportOptions::default(),
    )
    .map_err(|e| format!("{}: {e}", data.display()))?;
    agg.write(out).map_err(|e| e.to_string())?;
    Ok(agg.monomers())
}

/// Runs the comparison; prints a table (or JSON) and returns the JSON summary.
pub fn run(quick: bool, json_out: bool, extra: &[String]) -> Result<Value, String> {
    let o = parse_opts(quick, extra)?;
    let root = workspace_root();
    let bench_dir = root.parent().unwrap_or(&root).join("shared/bench/lammps");
    let tmp = std::env::var_os("TMPDIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/tmp"));
    let work = tmp.join("lmpbench");
    let lmp = on_path("lmp");
    let mpirun = on_path("mpirun");
    if lmp.is_none() {
        eprintln!("bench: {INSTALL_HINT}; timing our engine only");
    }
    if let (Some(sizes), true) = (&o.scaling, o.instructions) {
        return run_scaling_instructions(sizes, json_out, &root, &bench_dir, &work, lmp.as_deref());
    }
    if let Some(sizes) = &o.scaling {
        return run_scaling(
            &o,
            sizes,
            json_out,
            &root,
            &bench_dir,
            &work,
            lmp.as_deref(),
        );
    }
    let data = data_file(&o, &bench_dir, &work)?;
    let data = std::path::absolute(&data).unwrap_or(data);
    let bin = engine_binary(&root)?;
    let tdir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let state = tdir.path().join("state.json");
    let n = import_state(&data, &state)?;
    let input = bench_dir.join("in.aggregate");

    let mut ours1 = Vec::new();
    let mut ours1_cpu = Vec::new();
    let mut lmp1_cpu = Vec::new();
    let mut ratio1_cpu = Vec::new();
    let mut ours2 = Vec::new();
    let mut lmp1 = Vec::new();
    let mut lmp2 = Vec::new();
    let mut ratio1 = Vec::new();
    let mut speed2 = Vec::new();
    let mut ratio2 = Vec::new();
    let mut lmp_speed2 = Vec::new();
    let mut ours1_chunk = Vec::new();
    let mut ours2_chunk = Vec::new();
    let mut speed2_chunk = Vec::new();
    let mut bytes = f64::NAN;
    let mut lmp_mem_mb = f64::NAN;
    let mut loads = Vec::new();
    for rep in 0..o.reps {
        loads.push(loadavg());
        let one = run_ours(&bin, &state, o.steps, 1)?;
        let (r1, c1) = (one.rate, one.rate_per_cpu_s);
        bytes = one.bytes_per_monomer;
        ours1.push(r1);
        ours1_cpu.push(c1);
        ours1_chunk.push(one.chunk_median_rate);
        eprintln!("bench: rep {rep}: ours 1 thread {r1:.3e} monomer-steps/s");
        let mut l1 = f64::NAN;
        if let Some(lmp) = &lmp {
            let r = run_lammps(lmp, None, 1, &input, &data, o.steps, tdir.path())?;
            l1 = r.atoms as f64 * r.steps as f64 / r.loop_s;
            lmp_mem_mb = r.mem_mb_per_rank;
            lmp1.push(l1);
            ratio1.push(r1 / l1);
            let l1c = l1 / (0.01 * r.cpu_pct);
            lmp1_cpu.push(l1c);
            ratio1_cpu.push(c1 / l1c);
            eprintln!(
                "bench: rep {rep}: LAMMPS 1 rank {l1:.3e} monomer-steps/s ({}% CPU)",
                r.cpu_pct
            );
        }
        if o.two {
            let two = run_ours(&bin, &state, o.steps, 2)?;
            let r2 = two.rate;
            ours2.push(r2);
            speed2.push(r2 / r1);
            ours2_chunk.push(two.chunk_median_rate);
            speed2_chunk.push(two.chunk_median_rate / one.chunk_median_rate);
            eprintln!("bench: rep {rep}: ours 2 threads {r2:.3e} monomer-steps/s");
            if let (Some(lmp), Some(_)) = (&lmp, &mpirun) {
                match run_lammps(
                    lmp,
                    mpirun.as_deref(),
                    2,
                    &input,
                    &data,
                    o.steps,
                    tdir.path(),
                ) {
                    Ok(r) => {
                        let l2 = r.atoms as f64 * r.steps as f64 / r.loop_s;
                        lmp2.push(l2);
                        ratio2.push(r2 / l2);
                        lmp_speed2.push(l2 / l1);
                        eprintln!("bench: rep {rep}: LAMMPS 2 ranks {l2:.3e} monomer-steps/s");
                    }
                    Err(e) => eprintln!("bench: LAMMPS 2 ranks: {e}"),
                }
            }
        }
    }
    let in_process = if o.two {
        Some(in_process_threads(&bin, &state, n, o.reps)?)
    } else {
        None
    };
    let ms = |v: &[f64]| {
        let (m, lo, hi) = median_spread(v);
        json!({"median": m, "min": lo, "max": hi, "runs": v})
    };
    let med = |v: &[f64]| {
        let m = median_spread(v).0;
        if m.is_finite() {
            json!(m)
        } else {
            Value::Null
        }
    };
    let out = json!({
        "ours_1t_msps": med(&ours1),
        "lammps_1r_msps": med(&lmp1),
        "ratio_1t": med(&ratio1),
        "ours_2t_msps": med(&ours2),
        "speedup_2t": med(&speed2),
        "bytes_per_monomer": if bytes.is_finite() { json!(bytes) } else { Value::Null },
        "ours_1t_msps_per_cpu_s": med(&ours1_cpu),
        "lammps_1r_msps_per_cpu_s": med(&lmp1_cpu),
        "ratio_1t_cpu": med(&ratio1_cpu),
        "lammps_2r_msps": med(&lmp2),
        "ratio_2t_vs_lammps_2r": med(&ratio2),
        "lammps_speedup_2r": med(&lmp_speed2),
        "ours_1t_chunk_median_msps": med(&ours1_chunk),
        "ours_2t_chunk_median_msps": med(&ours2_chunk),
        "speedup_2t_chunk_median": med(&speed2_chunk),
        "lammps_bytes_per_monomer": if lmp_mem_mb.is_finite() { json!(lmp_mem_mb * 1048576.0 / n as f64) } else { Value::Null },
        "ours_1t_in_process_msps": in_process.as_ref().map(|p| p.msps[0]),
        "ours_2t_in_process_msps": in_process.as_ref().map(|p| p.msps[1]),
        "speedup_2t_in_process": in_process.as_ref().map(|p| p.speedup),
        "speedup_2t_in_process_lower_quartiles": in_process.as_ref().map(|p| p.speedup_q1),
        "detail": {
            "ours_1t_msps": ms(&ours1), "lammps_1r_msps": ms(&lmp1), "ratio_1t": ms(&ratio1),
            "ours_2t_msps": ms(&ours2), "speedup_2t": ms(&speed2),
            "ours_1t_msps_per_cpu_s": ms(&ours1_cpu), "lammps_1r_msps_per_cpu_s": ms(&lmp1_cpu),
            "ratio_1t_cpu": ms(&ratio1_cpu),
            "lammps_2r_msps": ms(&lmp2), "ratio_2t_vs_lammps_2r": ms(&ratio2),
            "ours_1t_chunk_median_msps": ms(&ours1_chunk),
            "ours_2t_chunk_median_msps": ms(&ours2_chunk),
            "speedup_2t_chunk_median": ms(&speed2_chunk),
            "loadavg_before_rep": loads,
            "in_process": in_process.as_ref().map(|p| p.report.clone()),
        },
        "monomers": n,
        "steps": o.steps,
        "reps": o.reps,
        "dt_s": DT_S,
        "data": data.display().to_string(),
        "lammps": lmp.as_ref().map(|p| p.display().to_string()),
    });
    if json_out {
        print_json(&out)?;
    } else {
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
            o.steps, o.reps, loads
        );
        println!("monomer-steps/s, median (min..max):");
        println!("  ours, 1 thread     {}", f(&ours1));
        if lmp.is_some() {
            println!("  LAMMPS, 1 rank     {}", f(&lmp1));
            println!("  ratio 1t/1r        {}", g(&ratio1));
            println!(
                "  per CPU second: ours {}, LAMMPS {}, ratio {}",
                f(&ours1_cpu),
                f(&lmp1_cpu),
                g(&ratio1_cpu)
            );
        } else {
            println!("  LAMMPS             not run: {INSTALL_HINT}");
        }
        if o.two {
            println!("  ours, 2 threads    {}", f(&ours2));
            println!("  speed-up 2t/1t     {}", g(&speed2));
            println!(
                "  the same from the median 10-step chunk of each run (robust to the machine's \
                 stalls): ours 1t {}, 2t {}, speed-up {}",
                f(&ours1_chunk),
                f(&ours2_chunk),
                g(&speed2_chunk)
            );
            if let Some(p) = &in_process {
                println!(
                    "  in one process, 1 and 2 threads alternating at random call by call: \
                     ours 1t {:.3e}, 2t {:.3e}, speed-up {:.2} (lower quartiles {:.2})",
                    p.msps[0], p.msps[1], p.speedup, p.speedup_q1
                );
            }
            if !lmp2.is_empty() {
                println!("  LAMMPS, 2 ranks    {}", f(&lmp2));
                println!("  ratio 2t/2r        {}", g(&ratio2));
                println!("  LAMMPS 2r/1r       {}", g(&lmp_speed2));
            }
        }
        println!("  ours bytes/monomer {bytes:.0} (engine buffers incl. contacts)");
        if lmp_mem_mb.is_finite() {
            println!(
                "  LAMMPS bytes/monomer {:.0} (its per-rank memory estimate)",
                lmp_mem_mb * 1048576.0 / n as f64
            );
        }
    }
    Ok(out)
}

/// Our engine on one state at 1 and 2 threads in one process (`jkr-contact compare --threads
/// 1,2`): the two thread counts alternate at random call by call, so the host's drifting load
/// falls on both alike, where the separate runs' totals and even their chunk medians scatter
/// by +-20 % on a shared VM (docs/performance.md, issue 8).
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
    // Calls of ~10 steps of the whole state, 100 per repetition (~3 s each on the 16k file).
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

/// Prints a report as pretty JSON on stdout.
fn print_json(out: &Value) -> Result<(), String> {
    println!(
        "{}",
        serde_json::to_string_pretty(out).map_err(|e| e.to_string())?
    );
    Ok(())
}

/// A JSON number with `decimals` decimals, or "-" for anything else (a size LAMMPS did not
/// run).
fn num_or_dash(v: &Value, decimals: usize) -> String {
    v.as_f64()
        .map_or("-".to_string(), |x| format!("{x:.decimals$}"))
}

/// The largest over the smallest value of `key` among `rows` (null with fewer than two).
fn max_over_min(rows: &[Value], key: &str) -> Value {
    let x: Vec<f64> = rows.iter().filter_map(|r| r[key].as_f64()).collect();
    if x.len() < 2 {
        return Value::Null;
    }
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &y| (a.min(y), b.max(y)));
    json!(hi / lo)
}

/// One size of a scaling run: the generator's data file (absolute path), its imported engine
/// state and its monomer count.
struct ScalingInput {
    data: PathBuf,
    state: PathBuf,
    monomers: usize,
}

/// The data file of every size in `sizes` (generated into `work` where missing) and its
/// engine state, imported into `dir`.
fn scaling_inputs(
    sizes: &[usize],
    bench_dir: &Path,
    work: &Path,
    dir: &Path,
) -> Result<Vec<ScalingInput>, String> {
    sizes
        .iter()
        .map(|&n| {
            let d = generated_data_file(n, bench_dir, work)?;
            let state = dir.join(format!("state{n}.json"));
            let monomers = import_state(&d, &state)?;
            Ok(ScalingInput {
                data: std::path::absolute(&d).unwrap_or(d),
                state,
                monomers,
            })
        })
        .collect()
}

/// `--scaling`: ns per monomer-step against the monomer count, ours (one process, all sizes
/// interleaved) and LAMMPS (1 rank, alternating over the sizes), and the largest over the
/// smallest cost of each (the target: within 15 %).
fn run_scaling(
    o: &Opts,
    sizes: &[usize],
    json_out: bool,
    root: &Path,
    bench_dir: &Path,
    work: &Path,
    lmp: Option<&Path>,
) -> Result<Value, String> {
    let bin = engine_binary(root)?;
    let tdir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let inputs = scaling_inputs(sizes, bench_dir, work, tdir.path())?;
    let monomers: Vec<usize> = inputs.iter().map(|x| x.monomers).collect();
    // Ours: ~10 steps of the largest system per call; 20 calls per size and repetition.
    let largest = monomers.iter().copied().max().unwrap_or(1);
    let mut cmd = Command::new(&bin);
    cmd.arg("compare");
    for st in inputs.iter().map(|x| &x.state) {
        cmd.arg("--state").arg(st);
    }
    cmd.args(["--dt-s", &DT_S.to_string(), "--threads", "1"])
        .args(["--calls", &(20 * o.reps * sizes.len()).to_string()])
        .args(["--monomer-steps-per-call", &(10 * largest).to_string()])
        .arg("--json");
    eprintln!(
        "bench: ours, {} sizes interleaved in one process",
        sizes.len()
    );
    let v = engine_json(&mut cmd, "compare")?;
    let field = |k: usize, key: &str| v["states"][k][key].as_f64().unwrap_or(f64::NAN);
    // LAMMPS: the same monomer-steps per run for every size.
    let mut lmp_ns: Vec<Vec<f64>> = vec![Vec::new(); sizes.len()];
    if let Some(lmp) = lmp {
        let input = bench_dir.join("in.aggregate");
        for rep in 0..o.reps {
            for (k, d) in inputs.iter().map(|x| &x.data).enumerate() {
                let steps = (8_000_000 / monomers[k].max(1)).max(50) as u64;
                let r = run_lammps(lmp, None, 1, &input, d, steps, tdir.path())?;
                let ns = 1e9 * r.loop_s / (r.steps as f64 * r.atoms as f64);
                eprintln!(
                    "bench: rep {rep}: LAMMPS {} monomers {ns:.1} ns/monomer-step",
                    r.atoms
                );
                lmp_ns[k].push(ns);
            }
        }
    }
    let rows: Vec<Value> = (0..sizes.len())
        .map(|k| {
            let (lmed, lmin, _) = median_spread(&lmp_ns[k]);
            let num = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
            json!({
                "monomers": monomers[k],
                "ours_median_ns_per_monomer_step": num(field(k, "median_ns_per_monomer_step")),
                "ours_lower_quartile_ns_per_monomer_step": num(field(k, "lower_quartile_ns_per_monomer_step")),
                "lammps_median_ns_per_monomer_step": num(lmed),
                "lammps_min_ns_per_monomer_step": num(lmin),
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
        "reps": o.reps,
        "dt_s": DT_S,
        "compare": v,
        "lammps": lmp.map(|p| p.display().to_string()),
    });
    if json_out {
        print_json(&out)?;
    } else {
        println!("ns per monomer-step, 1 thread / 1 rank (ours: median and lower quartile of the interleaved calls; LAMMPS: median and min of {} runs):", o.reps);
        for r in &rows {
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
    Ok(out)
}

/// How to get valgrind when it is missing.
pub const VALGRIND_HINT: &str = "valgrind not found (no `valgrind` on PATH): install Debian's \
     package with `apt-get update && apt-get install -y valgrind`";

/// Monomer-steps of the counted difference per size and code (~2.2e9 instructions of ours,
/// ~10 s under callgrind on the development VM).
const COUNTED_MONOMER_STEPS: usize = 2_000_000;

/// Steps of the shorter run of each pair: ours warms up 10 steps and then runs in 10-step
/// calls, so both runs hold whole calls.
const BASE_STEPS: u64 = 10;

/// The steps of the longer run's extra part for a system of `n` monomers: whole 10-step
/// calls, about [`COUNTED_MONOMER_STEPS`] monomer-steps, at least one call.
pub fn counted_steps(n: usize) -> u64 {
    ((COUNTED_MONOMER_STEPS / n.max(1)) as u64 / 10 * 10).max(10)
}

/// The total instruction count ("summary:" or "totals:" line) of a callgrind output file.
pub fn parse_callgrind_total(text: &str) -> Option<u64> {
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

/// `--scaling ... --instructions`: instructions per monomer-step against the monomer count,
/// ours (1 thread) and LAMMPS (1 rank) when installed, each from the difference of two runs
/// under callgrind; and the largest over the smallest of each.
fn run_scaling_instructions(
    sizes: &[usize],
    json_out: bool,
    root: &Path,
    bench_dir: &Path,
    work: &Path,
    lmp: Option<&Path>,
) -> Result<Value, String> {
    let valgrind = on_path("valgrind").ok_or_else(|| VALGRIND_HINT.to_string())?;
    let bin = engine_binary(root)?;
    let tdir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let input = bench_dir.join("in.aggregate");
    let mut rows = Vec::new();
    for ScalingInput {
        data: d,
        state: st,
        monomers: m,
    } in scaling_inputs(sizes, bench_dir, work, tdir.path())?
    {
        let extra = counted_steps(m);
        let ours = |steps: u64| -> Result<(u64, u64), String> {
            let mut args = vec![bin.display().to_string()];
            args.extend(bench_args(&st, steps, 1));
            let (ir, out) = callgrind(&valgrind, &args, tdir.path(), &format!("ours{m}.{steps}"))?;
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
                args.extend(lammps_args(&input, &d, steps));
                Ok(callgrind(&valgrind, &args, tdir.path(), &format!("lammps{m}.{steps}"))?.0)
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
        println!(
            "instructions per monomer-step, 1 thread / 1 rank (callgrind, difference of two runs):"
        );
        for r in &rows {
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
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_lammps_summary() {
        let out = "Per MPI rank memory allocation (min/avg/max) = 17.44 | 17.44 | 17.44 Mbytes\n\
                   Loop time of 5.8 on 1 procs for 1000 steps with 16000 atoms\n\n\
                   99.1% CPU use with 1 MPI tasks x 1 OpenMP threads\n";
        let r = parse_lammps(out).unwrap();
        assert_eq!((r.steps, r.atoms), (1000, 16000));
        assert_eq!(r.loop_s, 5.8);
        assert_eq!(r.cpu_pct, 99.1);
        assert_eq!(r.mem_mb_per_rank, 17.44);
    }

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
        // 2e6 / 2000 = 1000 steps; 2e6 / 137000 = 14.6, rounded down to whole 10-step calls.
        assert_eq!(counted_steps(2000), 1000);
        assert_eq!(counted_steps(137_000), 10);
        // Never fewer than one call, and whole calls always.
        for n in [1, 7, 3000, 64_000, 2_000_000] {
            let s = counted_steps(n);
            assert!(s >= 10 && s % 10 == 0, "{n}: {s}");
        }
    }

    #[test]
    fn command_lines() {
        // What run_lammps and the callgrind runs pass to lmp (in.aggregate's variables).
        let a = lammps_args(Path::new("in.aggregate"), Path::new("/d/data.agg"), 20);
        assert_eq!(
            a.join(" "),
            "-in in.aggregate -var data /d/data.agg -var nsteps 20 -var thermoN 20 -log none"
        );
        // What run_ours and the callgrind runs pass to jkr-contact.
        let b = bench_args(Path::new("s.json"), 30, 2);
        assert_eq!(
            b.join(" "),
            format!("bench --state s.json --dt-s {DT_S} --steps 30 --threads 2 --json")
        );
    }

    #[test]
    fn numbers_or_dashes() {
        assert_eq!(num_or_dash(&json!(1.23456), 3), "1.235");
        assert_eq!(num_or_dash(&Value::Null, 1), "-");
    }

    #[test]
    fn max_over_min_of_rows() {
        let rows = vec![json!({"a": 2.0}), json!({"a": 3.0}), json!({"b": 9.0})];
        assert_eq!(max_over_min(&rows, "a"), json!(1.5));
        assert_eq!(max_over_min(&rows, "b"), Value::Null);
    }

    #[test]
    fn median_and_spread() {
        assert_eq!(median_spread(&[3.0, 1.0, 2.0]), (2.0, 1.0, 3.0));
        assert_eq!(median_spread(&[4.0, 1.0]), (2.5, 1.0, 4.0));
        assert!(median_spread(&[]).0.is_nan());
    }

    #[test]
    fn options() {
        let o = parse_opts(true, &["--steps".into(), "50".into(), "--no-2t".into()]).unwrap();
        assert_eq!((o.steps, o.reps, o.two), (50, 2, false));
        assert!(parse_opts(false, &["--bogus".into()]).is_err());
        let o = parse_opts(false, &["--scaling".into(), "2000, 16000,137000".into()]).unwrap();
        assert_eq!(o.scaling, Some(vec![2000, 16000, 137000]));
        assert!(!o.instructions);
        let o = parse_opts(
            false,
            &[
                "--scaling".into(),
                "2000,4000".into(),
                "--instructions".into(),
            ],
        )
        .unwrap();
        assert!(o.instructions);
        // Instructions are counted only against size.
        let e = parse_opts(false, &["--instructions".into()]).unwrap_err();
        assert!(e.contains("--scaling"), "{e}");
        for bad in ["2000", "2000,abc", "50,2000", "2000,,4000"] {
            let e = parse_opts(false, &["--scaling".into(), bad.into()]).unwrap_err();
            assert!(e.contains(bad) && e.contains("100..=2000000"), "{e}");
        }
    }
}
