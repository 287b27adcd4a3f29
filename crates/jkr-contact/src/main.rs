//! `jkr-contact`: print material constants, run a two-monomer collision, benchmark the engine.

mod bench;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use jkr_contact::two_body::{run_pair_collision, PairCollision};
use jkr_contact::Material;

#[derive(Debug, Parser)]
#[command(
    name = "jkr-contact",
    version,
    about = "JKR monomer contact physics and particle engine"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print every derived constant of a material (unit in each key).
    Constants {
        /// `ice`, `silicate` or the path of a material JSON file.
        #[arg(long)]
        material: String,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Collide two monomers (head-on unless an impact parameter is given).
    Pair {
        /// `ice`, `silicate` or the path of a material JSON file.
        #[arg(long)]
        material: String,
        /// Relative approach speed (cm/s), > 0.
        #[arg(long)]
        v_rel_cm_s: f64,
        /// Normal damping coefficient k_n >= 0.
        #[arg(long, default_value_t = 0.0)]
        k_n: f64,
        /// Time step in units of t_c.
        #[arg(long, default_value_t = jkr_contact::engine::DEFAULT_DT_OVER_TC)]
        dt_over_tc: f64,
        /// Centre offset perpendicular to the approach, in units of r0.
        #[arg(long, default_value_t = 0.0)]
        impact_parameter_over_r0: f64,
        /// Print JSON (the only format).
        #[arg(long)]
        json: bool,
    },
    /// Time the engine on a random loosely connected aggregate.
    Bench {
        /// Number of monomers.
        #[arg(long, default_value_t = 16_000)]
        monomers: usize,
        /// Timed steps per thread count.
        #[arg(long, default_value_t = 200)]
        steps: u64,
        /// Comma-separated rayon thread counts.
        #[arg(long, default_value = "1,2", value_delimiter = ',')]
        threads: Vec<usize>,
        /// `ice`, `silicate` or a material JSON file.
        #[arg(long, default_value = "ice")]
        material: String,
        /// Aggregate seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Run on this engine state instead of a random aggregate: an aggregate JSON file
        /// (e.g. from `aggregate-gen import --lammps-data`); --monomers, --material and --seed
        /// are then ignored.
        #[arg(long, value_name = "FILE")]
        state: Option<std::path::PathBuf>,
        /// Time step (s) with --state [default: the engine default, 0.05 t_c].
        #[arg(long, requires = "state")]
        dt_s: Option<f64>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Time several engine states in one process, alternating in random order call by call: compares
    /// numberings or sizes of aggregates on a busy machine, where separate runs differ by the
    /// host's load.
    Compare {
        /// Engine state (aggregate JSON file); give it once per state, the first is the
        /// reference of the ratios.
        #[arg(long = "state", value_name = "FILE", required = true)]
        states: Vec<std::path::PathBuf>,
        /// Time step (s) [default: the engine default, 0.05 t_c].
        #[arg(long)]
        dt_s: Option<f64>,
        /// Rayon thread counts, comma-separated (e.g. 1,2): every state runs at each, in a
        /// pool of its own, and the report gives each state's speed-up over one thread.
        #[arg(long, value_delimiter = ',', default_value = "1")]
        threads: Vec<usize>,
        /// Calls in all, in rounds that run every state at every thread count once in a
        /// random order (at least 7 per state and thread count: the first 4 are warm-up).
        #[arg(long, default_value_t = 400)]
        calls: usize,
        /// Monomer-steps per call (a state of n monomers runs round(this / n) steps).
        #[arg(long, default_value_t = 160_000)]
        monomer_steps_per_call: u64,
        /// Seed of the random order within each round.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// An engine state file (docs/formats.md "Engine state file").
fn read_state(
    path: &std::path::Path,
) -> Result<jkr_contact::engine::StateFile, Box<dyn std::error::Error>> {
    let text = std::fs::read(path).map_err(|e| format!("--state {}: {e}", path.display()))?;
    let st: jkr_contact::engine::StateFile =
        serde_json::from_slice(&text).map_err(|e| format!("--state {}: {e}", path.display()))?;
    let n = st.state.positions_cm.len();
    if n == 0 {
        return Err(format!("--state {}: 0 monomers: allowed at least 1", path.display()).into());
    }
    // The bound of aggregate files (aggregate_gen::MAX_COORDINATE_OVER_R0): beyond, f64
    // cannot resolve a contact overlap.
    let max = 1e6 * st.material.r0_cm;
    if let Some(k) = st
        .state
        .positions_cm
        .iter()
        .position(|x| x.abs().max_element() > max)
    {
        return Err(format!(
            "--state {}: positions_cm[{k}] = {}: allowed |coordinate| <= {max:e} cm (1e6 r0)",
            path.display(),
            st.state.positions_cm[k]
        )
        .into());
    }
    Ok(st)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli.command) {
        Ok(text) => {
            jkr_contact::outln!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cmd: Command) -> Result<String, Box<dyn std::error::Error>> {
    match cmd {
        Command::Constants { material, json } => {
            let c = Material::from_name_or_file(&material)?.constants()?;
            let value = serde_json::to_value(&c)?;
            if json {
                return Ok(serde_json::to_string_pretty(&value)?);
            }
            let mut out = String::new();
            if let serde_json::Value::Object(map) = value {
                for (k, v) in map {
                    out.push_str(&format!("{k:<28} {v}\n"));
                }
            }
            Ok(out.trim_end().to_string())
        }
        Command::Pair {
            material,
            v_rel_cm_s,
            k_n,
            dt_over_tc,
            impact_parameter_over_r0,
            json: _,
        } => {
            let m = Material::from_name_or_file(&material)?;
            let r = run_pair_collision(
                &m,
                PairCollision {
                    v_rel_cm_s,
                    k_n,
                    dt_over_tc,
                    impact_parameter_over_r0,
                },
            )?;
            Ok(serde_json::to_string_pretty(&r)?)
        }
        Command::Bench {
            monomers,
            steps,
            threads,
            material,
            seed,
            state,
            dt_s,
            json,
        } => {
            if threads.is_empty() || threads.contains(&0) {
                return Err("--threads: allowed a comma-separated list of counts >= 1".into());
            }
            let r = match state {
                None => {
                    let m = Material::from_name_or_file(&material)?;
                    bench::run_bench(&m, monomers, steps, &threads, seed)?
                }
                Some(path) => {
                    let st = read_state(&path)?;
                    let config = bench::state_config(&st, dt_s)?;
                    bench::run_bench_state(&st, config, steps, &threads)?
                }
            };
            if json {
                return Ok(serde_json::to_string_pretty(&r)?);
            }
            let mut out = format!(
                "{} monomers ({}), {} contacts, dt = {} t_c, bit-identical across threads: {}\n",
                r.monomers, r.material, r.contacts_initial, r.dt_over_tc, r.bit_identical
            );
            for run in &r.runs {
                out.push_str(&format!(
                    "threads {}: {:.3e} monomer-steps/s (median 10-step chunk {:.3e}), {:.3e} contact-updates/s, {} steps in {:.2} s, {:.0} bytes/monomer\n",
                    run.threads, run.monomer_steps_per_s, run.median_chunk_monomer_steps_per_s, run.contact_updates_per_s, run.steps, run.wall_s,
                    run.memory_bytes as f64 / r.monomers.max(1) as f64
                ));
            }
            Ok(out.trim_end().to_string())
        }
        Command::Compare {
            states,
            dt_s,
            threads,
            calls,
            monomer_steps_per_call,
            seed,
            json,
        } => {
            let st = states
                .iter()
                .map(|p| read_state(p))
                .collect::<Result<Vec<_>, _>>()?;
            let o = bench::CompareOptions {
                threads: threads.clone(),
                calls,
                monomer_steps_per_call,
                seed,
            };
            let r = bench::compare_states(&st, dt_s, &o)?;
            if json {
                let mut v = serde_json::to_value(&r)?;
                for (e, r) in v["states"]
                    .as_array_mut()
                    .into_iter()
                    .flatten()
                    .zip(&r.states)
                {
                    e["file"] = serde_json::json!(states[r.state].display().to_string());
                }
                return Ok(serde_json::to_string_pretty(&v)?);
            }
            let mut out = format!(
                "{calls} calls, ~{monomer_steps_per_call} monomer-steps each, seed {seed}\n"
            );
            for e in &r.states {
                let speedup = e.speedup_over_one_thread.map_or(String::new(), |s| {
                    format!(", speed-up over 1 thread {s:.3}")
                });
                out.push_str(&format!(
                    "{} on {} thread(s): {} monomers, {} steps/call, {} timed calls ({} with a rebuild): median {:.1} ns/monomer-step, lower quartile {:.1}, median / first {:.3}{speedup}\n",
                    states[e.state].display(), e.threads, e.monomers, e.steps_per_call, e.timed_calls, e.calls_with_rebuild,
                    e.median_ns_per_monomer_step, e.lower_quartile_ns_per_monomer_step, e.median_ratio_to_first
                ));
            }
            Ok(out.trim_end().to_string())
        }
    }
}
