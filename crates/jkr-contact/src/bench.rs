//! Engine throughput benchmark on a loosely connected random aggregate (`jkr-contact bench`).

use std::time::Instant;

use glam::DVec3;
use jkr_contact::engine::{Boundary, Engine, EngineConfig, EngineError, StateFile};
use jkr_contact::synthetic::random_aggregate;
use jkr_contact::Material;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

/// One thread count's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct BenchRun {
    /// rayon threads.
    pub threads: usize,
    /// Steps timed.
    pub steps: u64,
    /// Wall time of the timed steps (s).
    pub wall_s: f64,
    /// Monomers x steps per second.
    pub monomer_steps_per_s: f64,
    /// The median over the timed 10-step chunks of their monomer-steps per second: the
    /// speed of an undisturbed chunk, robust to the millisecond stalls of a shared machine
    /// (which the total above includes; it also leaves out the rare chunk with a rebuild).
    #[serde(default)]
    pub median_chunk_monomer_steps_per_s: f64,
    /// Contacts x steps per second (contact updates).
    pub contact_updates_per_s: f64,
    /// Pair-list entries (contacts + candidates) x steps per second.
    pub pair_updates_per_s: f64,
    /// Pair-list rebuilds during the timed steps.
    pub rebuilds: u64,
    /// Mean contacts per step.
    pub mean_contacts: f64,
    /// Relative ledger error over the timed steps.
    pub ledger_relative_error: f64,
    /// Heap bytes held by the engine's buffers at the end ([`Engine::memory_bytes`]).
    #[serde(default)]
    pub memory_bytes: usize,
    /// CPU time (user + system, all threads of the process) of the timed steps (s), from
    /// /proc/self/stat (10 ms ticks); `None` where unavailable. Less sensitive than the wall
    /// time to a busy machine (descheduled time does not count).
    #[serde(default)]
    pub cpu_s: Option<f64>,
}

/// The median of `v` (NaN if empty); sorts `v` (NaNs last).
pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// CPU time of this process so far (s), Linux /proc/self/stat (utime + stime, 100 Hz ticks).
pub(crate) fn process_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name: state is field 3, utime 14, stime 15.
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// The whole benchmark.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct BenchReport {
    /// Material name.
    pub material: String,
    /// Monomers.
    pub monomers: usize,
    /// Contacts at the start.
    pub contacts_initial: usize,
    /// dt / t_c.
    pub dt_over_tc: f64,
    /// Seed of the aggregate.
    pub seed: u64,
    /// One entry per thread count.
    pub runs: Vec<BenchRun>,
    /// True when every thread count gave bit-identical final positions, velocities, spins
    /// and contact records.
    pub bit_identical: bool,
}

/// Times `steps` engine steps on a `monomers`-monomer random aggregate for each thread count.
pub(crate) fn run_bench(
    material: &Material,
    monomers: usize,
    steps: u64,
    threads: &[usize],
    seed: u64,
) -> Result<BenchReport, EngineError> {
    let c = material.constants()?;
    let (pos, vel) = random_aggregate(material, monomers, seed, 0.05, 100.0)?;
    let state = StateFile {
        material: material.clone(),
        state: jkr_contact::engine::State::moving(pos, vel),
        box_side_cm: None,
    };
    let config = EngineConfig::with_default_dt(&c, 0.0, Boundary::Open);
    let mut r = run_bench_state(&state, config, steps, threads)?;
    r.seed = seed;
    r.dt_over_tc = jkr_contact::engine::DEFAULT_DT_OVER_TC;
    Ok(r)
}

/// A rayon pool of `threads` threads (at least one).
fn pool_of(threads: usize) -> Result<rayon::ThreadPool, EngineError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|_| EngineError::Parameter {
            name: "threads",
            value: threads as f64,
            allowed: "a thread count the system can start",
        })
}

/// The engine configuration of `state`'s material without damping: the default time step
/// (0.05 t_c), or `dt_s` when given (checked by [`Engine::new`]).
pub(crate) fn state_config(
    state: &StateFile,
    dt_s: Option<f64>,
) -> Result<EngineConfig, EngineError> {
    let c = state.material.constants()?;
    let mut config = EngineConfig::with_default_dt(&c, 0.0, Boundary::Open);
    if let Some(dt) = dt_s {
        config.dt_s = dt;
    }
    Ok(config)
}

/// The engine of `state` with `config`, its boundary taken from the state.
fn engine_of(state: &StateFile, mut config: EngineConfig) -> Result<Engine, EngineError> {
    config.boundary = match state.box_side_cm {
        Some(side_cm) => Boundary::Periodic { side_cm },
        None => Boundary::Open,
    };
    Engine::new(&state.material, state.state.clone(), config)
}

/// The final state a thread count's run is compared on: positions, velocities, spins and
/// contact records (bit-identical for any thread count, docs/architecture.md).
#[derive(Debug, PartialEq)]
struct FinalState {
    positions: Vec<DVec3>,
    velocities: Vec<DVec3>,
    spins: Vec<DVec3>,
    contacts: Vec<jkr_contact::ContactRecord>,
}

impl FinalState {
    fn of(e: &Engine) -> Self {
        Self {
            positions: e.positions().to_vec(),
            velocities: e.velocities().to_vec(),
            spins: e.angular_velocities().to_vec(),
            contacts: e.contacts(),
        }
    }
}

/// Times `steps` steps of an engine built from `state` with `config` (its boundary is taken
/// from the state) for each thread count. The report's seed is 0.
pub(crate) fn run_bench_state(
    state: &StateFile,
    config: EngineConfig,
    steps: u64,
    threads: &[usize],
) -> Result<BenchReport, EngineError> {
    let material = &state.material;
    let c = material.constants()?;
    let monomers = state.state.len();
    let mut runs = Vec::new();
    let mut finals: Vec<FinalState> = Vec::new();
    let mut contacts_initial = 0;
    for &t in threads {
        let pool = pool_of(t)?;
        let (run, fin) = pool.install(|| -> Result<(BenchRun, FinalState), EngineError> {
            let n = monomers;
            let mut e = engine_of(state, config)?;
            contacts_initial = e.contact_count();
            // Warm-up (first touches, buffers at capacity).
            e.run(10);
            let l0 = e.ledger();
            let r0 = e.pair_list_rebuilds();
            let mut contact_sum = 0u64;
            let mut pair_sum = 0u64;
            let cpu0 = process_cpu_s();
            let t0 = Instant::now();
            let chunk = 10u64;
            let mut done = 0;
            let mut chunk_rates = Vec::with_capacity(steps.div_ceil(chunk) as usize);
            while done < steps {
                let k = chunk.min(steps - done);
                let tc = Instant::now();
                e.run(k);
                chunk_rates.push((n as f64 * k as f64) / tc.elapsed().as_secs_f64().max(1e-9));
                done += k;
                contact_sum += k * e.contact_count() as u64;
                pair_sum += k * e.pair_list_len() as u64;
            }
            let wall = t0.elapsed().as_secs_f64().max(1e-9);
            let cpu_s = process_cpu_s().zip(cpu0).map(|(a, b)| a - b);
            let run = BenchRun {
                threads: t,
                steps,
                wall_s: wall,
                monomer_steps_per_s: (n as f64 * steps as f64) / wall,
                median_chunk_monomer_steps_per_s: median(&mut chunk_rates),
                contact_updates_per_s: contact_sum as f64 / wall,
                pair_updates_per_s: pair_sum as f64 / wall,
                rebuilds: e.pair_list_rebuilds() - r0,
                mean_contacts: contact_sum as f64 / steps.max(1) as f64,
                ledger_relative_error: e.ledger().relative_error_since(&l0),
                memory_bytes: e.memory_bytes(),
                cpu_s,
            };
            Ok((run, FinalState::of(&e)))
        })?;
        runs.push(run);
        finals.push(fin);
    }
    let bit_identical = finals.windows(2).all(|w| w[0] == w[1]);
    Ok(BenchReport {
        material: material.name.clone(),
        monomers,
        contacts_initial,
        dt_over_tc: config.dt_s / c.t_c_s,
        seed: 0,
        runs,
        bit_identical,
    })
}

/// Options of [`compare_states`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct CompareOptions {
    /// Rayon thread counts: every state runs at each of them, in a pool of its own.
    pub threads: Vec<usize>,
    /// Calls in all, each on one state at one thread count: rounds in which every such
    /// entry runs once, in a random order (rounded up to whole rounds).
    pub calls: usize,
    /// Monomer-steps per call: a state of n monomers runs round(this / n) steps per call, at
    /// least one, so that every call takes about the same time whatever the size.
    pub monomer_steps_per_call: u64,
    /// Seed of the order of the entries in each round.
    pub seed: u64,
}

/// One state at one thread count in a [`CompareReport`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct CompareEntry {
    /// Index of the state in the list given.
    pub state: usize,
    /// Rayon threads of this entry's engine.
    pub threads: usize,
    /// Monomers.
    pub monomers: usize,
    /// Steps per call.
    pub steps_per_call: u64,
    /// Calls that ran this entry.
    pub calls: usize,
    /// Calls whose time entered the statistics: all but the first four (warm-up) and, when
    /// at least three calls remain without one, those with a pair-list rebuild.
    pub timed_calls: usize,
    /// Calls with a pair-list rebuild (left out of the statistics when enough remain).
    pub calls_with_rebuild: usize,
    /// Median over the timed calls of the wall time per monomer-step (ns).
    pub median_ns_per_monomer_step: f64,
    /// Lower quartile of the same (ns): the least disturbed calls on a busy machine.
    pub lower_quartile_ns_per_monomer_step: f64,
    /// `median_ns_per_monomer_step` divided by that of the first entry.
    pub median_ratio_to_first: f64,
    /// The same state's one-thread median divided by this entry's median (the speed-up
    /// over one thread), when one thread is among the thread counts.
    pub speedup_over_one_thread: Option<f64>,
}

/// The result of [`compare_states`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct CompareReport {
    /// The options it ran with.
    pub options: CompareOptions,
    /// One entry per state and thread count: the states in the order given, and for each
    /// the thread counts in the order given.
    pub states: Vec<CompareEntry>,
}

/// Warm-up calls per entry left out of [`compare_states`]' statistics.
const COMPARE_WARMUP_CALLS: usize = 4;

/// Times several engine states in one process, alternating: every state at every thread
/// count of `options.threads` is an entry (its own engine, in a rayon pool of that many
/// threads); the calls come in rounds in which every entry runs once, in a random (seeded)
/// order, each for about `monomer_steps_per_call` monomer-steps, and each entry's calls are
/// summarised by their median and lower quartile of the time per monomer-step. On a shared
/// machine whose speed drifts with the neighbours' load, separate processes run at different
/// moments and compare the load as much as the states; calls interleaved at random see the
/// same load on average (docs/performance.md, issue 8: repeated comparisons of the same pair
/// of states agree within a few per cent where separate runs scatter by 10-25 %). The random
/// choice matters: alternating by call parity aliased with something periodic on the
/// development host. Each call's timer starts once every thread of its pool is awake (a pool
/// that sat idle during the other entries' calls would otherwise pay a wake-up of tens of
/// microseconds inside its first parallel pass). `dt_s` replaces the engine's default time
/// step when given.
pub(crate) fn compare_states(
    states: &[StateFile],
    dt_s: Option<f64>,
    options: &CompareOptions,
) -> Result<CompareReport, EngineError> {
    if states.is_empty() {
        return Err(EngineError::Parameter {
            name: "states",
            value: 0.0,
            allowed: "at least one engine state",
        });
    }
    if let Some(&t) = options.threads.iter().find(|&&t| t == 0) {
        return Err(EngineError::Parameter {
            name: "threads",
            value: t as f64,
            allowed: "thread counts >= 1",
        });
    }
    if options.threads.is_empty() {
        return Err(EngineError::Parameter {
            name: "threads (number of thread counts)",
            value: 0.0,
            allowed: ">= 1",
        });
    }
    let mut sorted = options.threads.clone();
    sorted.sort_unstable();
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        return Err(EngineError::Parameter {
            name: "threads (a thread count given twice)",
            value: w[0] as f64,
            allowed: "each thread count once",
        });
    }
    let entries: Vec<(usize, usize)> = (0..states.len())
        .flat_map(|s| (0..options.threads.len()).map(move |t| (s, t)))
        .collect();
    let min_calls = entries.len() * (COMPARE_WARMUP_CALLS + 3);
    if options.calls < min_calls {
        return Err(EngineError::Parameter {
            name: "calls",
            value: options.calls as f64,
            allowed: "at least 7 per state and thread count (4 warm-up calls, 3 timed)",
        });
    }
    if options.monomer_steps_per_call == 0 {
        return Err(EngineError::Parameter {
            name: "monomer_steps_per_call",
            value: 0.0,
            allowed: ">= 1",
        });
    }
    let pools = options
        .threads
        .iter()
        .map(|&t| pool_of(t))
        .collect::<Result<Vec<_>, _>>()?;
    let mut engines = Vec::with_capacity(entries.len());
    for &(s, t) in &entries {
        let st = &states[s];
        engines.push(pools[t].install(|| engine_of(st, state_config(st, dt_s)?))?);
    }
    let steps: Vec<u64> = engines
        .iter()
        .map(|e| {
            ((options.monomer_steps_per_call as f64 / e.len().max(1) as f64).round() as u64).max(1)
        })
        .collect();
    // Per entry: (ns per monomer-step, had a rebuild) of every call after the warm-up.
    let mut times: Vec<Vec<(f64, bool)>> = vec![Vec::new(); entries.len()];
    let mut calls = vec![0usize; entries.len()];
    let mut rng = Pcg64::seed_from_u64(options.seed);
    let mut round: Vec<usize> = (0..entries.len()).collect();
    let rounds = options.calls.div_ceil(entries.len());
    for k in (0..rounds).flat_map(|_| {
        round.shuffle(&mut rng);
        round.clone()
    }) {
        let (e, n) = (&mut engines[k], steps[k]);
        let (elapsed, rebuilt) = pools[entries[k].1].install(|| {
            rayon::broadcast(|_| ());
            let r0 = e.pair_list_rebuilds();
            let t0 = Instant::now();
            e.run(n);
            (t0.elapsed(), e.pair_list_rebuilds() != r0)
        });
        let ns = elapsed.as_secs_f64() * 1e9 / (n as f64 * e.len().max(1) as f64);
        calls[k] += 1;
        if calls[k] > COMPARE_WARMUP_CALLS {
            times[k].push((ns, rebuilt));
        }
    }
    let mut out: Vec<CompareEntry> = Vec::with_capacity(entries.len());
    for (k, t) in times.iter().enumerate() {
        let calls_with_rebuild = t.iter().filter(|x| x.1).count();
        let mut v: Vec<f64> = if t.len() - calls_with_rebuild >= 3 {
            t.iter().filter(|x| !x.1).map(|x| x.0).collect()
        } else {
            t.iter().map(|x| x.0).collect()
        };
        let med = median(&mut v);
        let q1 = v.get(v.len() / 4).copied().unwrap_or(f64::NAN);
        out.push(CompareEntry {
            state: entries[k].0,
            threads: options.threads[entries[k].1],
            monomers: engines[k].len(),
            steps_per_call: steps[k],
            calls: calls[k],
            timed_calls: v.len(),
            calls_with_rebuild,
            median_ns_per_monomer_step: med,
            lower_quartile_ns_per_monomer_step: q1,
            median_ratio_to_first: f64::NAN,
            speedup_over_one_thread: None,
        });
    }
    let first = out
        .first()
        .map_or(f64::NAN, |e| e.median_ns_per_monomer_step);
    let one_thread: Vec<Option<f64>> = (0..states.len())
        .map(|s| {
            out.iter()
                .find(|e| e.state == s && e.threads == 1)
                .map(|e| e.median_ns_per_monomer_step)
        })
        .collect();
    for e in &mut out {
        e.median_ratio_to_first = e.median_ns_per_monomer_step / first;
        e.speedup_over_one_thread = one_thread[e.state].map(|t1| t1 / e.median_ns_per_monomer_step);
    }
    Ok(CompareReport {
        options: options.clone(),
        states: out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_state(seed: u64) -> StateFile {
        let m = Material::ice();
        let (pos, vel) = random_aggregate(&m, 200, seed, 0.05, 100.0).unwrap();
        StateFile {
            material: m,
            state: jkr_contact::engine::State::moving(pos, vel),
            box_side_cm: None,
        }
    }

    fn options(calls: usize) -> CompareOptions {
        CompareOptions {
            threads: vec![1],
            calls,
            monomer_steps_per_call: 1000,
            seed: 3,
        }
    }

    /// Every call runs exactly one state, each state as often (rounds); the warm-up calls are
    /// left out; the steps per call follow the monomer count; the first state's ratio to
    /// itself is 1.
    #[test]
    fn compare_accounts_for_every_call() {
        let states = [small_state(1), small_state(2)];
        let o = options(40);
        let r = compare_states(&states, None, &o).unwrap();
        for e in &r.states {
            assert_eq!(e.calls, 20);
            assert_eq!(e.monomers, 200);
            assert_eq!(e.steps_per_call, 5); // 1000 / 200
            let kept = e.calls - COMPARE_WARMUP_CALLS;
            assert!(e.timed_calls == kept || e.timed_calls == kept - e.calls_with_rebuild);
            assert!(e.lower_quartile_ns_per_monomer_step <= e.median_ns_per_monomer_step);
            assert!(e.median_ns_per_monomer_step > 0.0);
        }
        assert_eq!(r.states[0].median_ratio_to_first, 1.0);
        assert_eq!(r.states[0].speedup_over_one_thread, Some(1.0));
    }

    /// Two thread counts: one entry per state and thread count, state-major, each with its
    /// share of the calls; the one-thread entry's speed-up over itself is exactly 1 and the
    /// two-thread entry's is the ratio of the two medians (the definition).
    #[test]
    fn compare_runs_every_state_at_every_thread_count() {
        let states = [small_state(1), small_state(2)];
        let o = CompareOptions {
            threads: vec![1, 2],
            ..options(40)
        };
        let r = compare_states(&states, None, &o).unwrap();
        let keys: Vec<(usize, usize)> = r.states.iter().map(|e| (e.state, e.threads)).collect();
        assert_eq!(keys, [(0, 1), (0, 2), (1, 1), (1, 2)]);
        for pair in r.states.chunks(2) {
            assert_eq!(pair[0].calls, 10);
            assert_eq!(pair[1].calls, 10);
            assert_eq!(pair[0].speedup_over_one_thread, Some(1.0));
            let s = pair[1].speedup_over_one_thread.unwrap();
            let want = pair[0].median_ns_per_monomer_step / pair[1].median_ns_per_monomer_step;
            assert_eq!(s, want);
        }
        // Without one thread among the counts there is no speed-up to report.
        let o = CompareOptions {
            threads: vec![2],
            ..options(14)
        };
        let r = compare_states(&states, None, &o).unwrap();
        assert!(r.states.iter().all(|e| e.speedup_over_one_thread.is_none()));
    }

    /// Thread lists that cannot be run are refused naming the option: a zero, a repeated
    /// count, an empty list.
    #[test]
    fn compare_rejects_bad_thread_lists() {
        let states = [small_state(1)];
        for bad in [vec![0], vec![1, 1], vec![]] {
            let o = CompareOptions {
                threads: bad.clone(),
                ..options(40)
            };
            let e = compare_states(&states, None, &o).unwrap_err().to_string();
            assert!(e.contains("threads"), "{bad:?}: {e}");
        }
    }

    /// Bad options name the value: 13 calls for two states (14 needed), no state at all.
    #[test]
    fn compare_rejects_too_few_calls_and_no_state() {
        let states = [small_state(1), small_state(2)];
        let e = compare_states(&states, None, &options(13))
            .unwrap_err()
            .to_string();
        assert!(e.contains("calls") && e.contains("13"), "{e}");
        let e = compare_states(&[], None, &options(40))
            .unwrap_err()
            .to_string();
        assert!(e.contains("states"), "{e}");
    }

    /// The median helper of the benchmark: middle value, or the mean of the two middle values.
    #[test]
    fn bench_median_of_odd_and_even_counts() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&mut []).is_nan());
    }

    /// The benchmark driver itself: rates positive and finite, thread counts bit-identical.
    #[test]
    fn bench_driver_reports_rates() {
        let r = run_bench(&Material::ice(), 2500, 5, &[1, 2], 3).unwrap();
        assert!(r.bit_identical);
        assert_eq!(r.runs.len(), 2);
        assert!(
            r.contacts_initial >= r.monomers - 1,
            "random walk tree: >= N - 1 bonds"
        );
        for run in &r.runs {
            assert!(run.monomer_steps_per_s.is_finite() && run.monomer_steps_per_s > 0.0);
            // 5 steps: one chunk, whose rate is the total's up to the timer calls around it.
            let chunk = run.median_chunk_monomer_steps_per_s;
            assert!(
                chunk.is_finite() && chunk >= run.monomer_steps_per_s,
                "{chunk}"
            );
            assert!(run.contact_updates_per_s > 0.0);
            assert!(run.ledger_relative_error < 1e-3);
        }
    }
}
