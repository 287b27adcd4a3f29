//! `collision-sim run --pebble FILE --v0-cm-s V [--seed S] [--out DIR] [--json] ...`
//!
//! One pebble-pebble collision (paper Sect. 2.2 and 4) with its outputs in one folder.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use aggregate_gen::Aggregate;
use clap::{Parser, Subcommand};
use collision_sim::{
    finished_run, remove_checkpoint, write_outputs, CheckpointOptions, CollisionError,
    CollisionParams, CollisionRun, MovieOptions, OutputOptions, Progress, StopRule,
};

#[derive(Parser, Debug)]
#[command(
    name = "collision-sim",
    version,
    about = "Pebble-pebble collisions and the contact-surface measurement"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Collide two copies of a pebble (the second randomly rotated) and measure the contact.
    Run(RunArgs),
    /// Write a synthetic test pebble (FCC lattice sites with vacancies, carved to a sphere; for
    /// tests and benchmarks, not a paper pebble: use aggregate-gen for those).
    TestPebble(TestPebbleArgs),
}

#[derive(clap::Args, Debug)]
struct TestPebbleArgs {
    /// Carving radius in units of r0.
    #[arg(long)]
    radius_r0: f64,
    /// Fraction of FCC sites kept (filling factor ~ 0.74 x keep; > 0.2 for one body).
    #[arg(long, default_value_t = 0.3)]
    keep: f64,
    /// Seed of the vacancies.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output aggregate file.
    #[arg(long)]
    out: PathBuf,
}

fn test_pebble(args: &TestPebbleArgs) -> Result<(), CollisionError> {
    if !(args.radius_r0.is_finite() && args.radius_r0 >= 1.0 && args.radius_r0 <= 200.0) {
        return Err(CollisionError::BadParameter {
            name: "radius_r0",
            value: args.radius_r0.to_string(),
            allowed: "in [1, 200]".into(),
        });
    }
    if !(args.keep.is_finite() && args.keep > 0.2 && args.keep <= 1.0) {
        return Err(CollisionError::BadParameter {
            name: "keep",
            value: args.keep.to_string(),
            allowed: "in (0.2, 1] (above the FCC site percolation threshold)".into(),
        });
    }
    let state = jkr_contact::synthetic::lattice_pebble(args.radius_r0, args.keep, args.seed);
    if state.is_empty() {
        return Err(CollisionError::BadParameter {
            name: "keep",
            value: args.keep.to_string(),
            allowed: "a value that keeps at least one lattice site of this radius and seed".into(),
        });
    }
    let p = Aggregate::from_state(jkr_contact::Material::ice(), state, None);
    p.write(&args.out)?;
    log(&format!(
        "wrote {} ({} monomers, {} contacts)",
        args.out.display(),
        p.monomers(),
        p.state.contacts.len()
    ));
    Ok(())
}

#[derive(clap::Args, Debug)]
struct RunArgs {
    /// Pebble file (aggregate-gen JSON).
    #[arg(long)]
    pebble: PathBuf,
    /// A different second pebble (same material); default: a copy of --pebble.
    #[arg(long)]
    pebble_b: Option<PathBuf>,
    /// Relative collision speed v0 (cm/s); each pebble moves at v0/2.
    #[arg(long, allow_negative_numbers = true)]
    v0_cm_s: f64,
    /// Seed of the random rotation of the second pebble.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder (default: collision-runs/<pebble>-v0-<V>-seed-<S>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the JSON summary on stdout.
    #[arg(long)]
    json: bool,
    /// Normal damping coefficient k_n (paper: 0 in collisions).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    k_n: f64,
    /// Time step in units of t_c.
    #[arg(long, default_value_t = 0.05)]
    dt_over_tc: f64,
    /// Hard step cap.
    #[arg(long, default_value_t = StopRule::default().max_steps)]
    max_steps: u64,
    /// Initial gap between the closest monomers of the two pebbles, in r0.
    #[arg(long, default_value_t = 0.05)]
    gap_over_r0: f64,
    /// Time between samples of the connection time series and the stopping rule (t_c).
    #[arg(long, default_value_t = StopRule::default().check_every_tc)]
    check_every_tc: f64,
    /// How long the settled condition must hold (t_c).
    #[arg(long, default_value_t = StopRule::default().settle_window_tc)]
    settle_window_tc: f64,
    /// Relative-speed limit for "settled", as a fraction of v0.
    #[arg(long, default_value_t = StopRule::default().settle_v_rel_frac)]
    settle_v_frac: f64,
    /// 0: the contact set must not change during the settle window; n: the total contact
    /// count may drift by n (loosened rule).
    #[arg(long, default_value_t = 0)]
    contact_tol: usize,
    /// How long the separated condition must hold (t_c).
    #[arg(long, default_value_t = StopRule::default().separation_window_tc)]
    separation_window_tc: f64,
    /// Write VTK snapshots (first, maximum compression, last).
    #[arg(long)]
    vtk: bool,
    /// Write a ParaView movie: one frame every T t_c (rounded to whole steps; T >= --dt-over-tc)
    /// plus the final state, as movie/frame_NNNNNN.vtp and the index movie/collision.pvd, i.e.
    /// ceil(steps / F) + 1 frames for F = round(T / dt_over_tc) steps. ASCII VTK: about 230
    /// bytes per monomer per frame (0.3 MB for 1280 monomers). At most 20000 frames for a run
    /// to --max-steps.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    vtk_every_tc: Option<f64>,
    /// Skip the Fig. 3 SVG and the PNG preview strip (strip.png).
    #[arg(long)]
    no_figure: bool,
    /// Overwrite a folder that already holds a finished run, or start afresh in a folder
    /// holding a checkpoint (which the new run's replace).
    #[arg(long)]
    force: bool,
    /// Write a checkpoint (checkpoint.json in the run folder) every this many seconds of wall
    /// time (fractions allowed; 0: only on a signal). SIGTERM, SIGINT and SIGUSR1 always
    /// write one and exit with 128 + the signal number (143, 130, 138); the same command on
    /// the same folder then resumes bit-identically.
    #[arg(long, default_value_t = jkr_contact::checkpoint::DEFAULT_CHECKPOINT_EVERY_S)]
    checkpoint_every_s: f64,
    /// Also write a checkpoint every this many steps (at the first sample after; tests).
    #[arg(long, hide = true)]
    checkpoint_every_steps: Option<u64>,
    /// Write the initial two-pebble state to this file as a jkr-contact engine state (JSON,
    /// what `jkr-contact bench --state` and `compare --state` read: e.g. to time a collision
    /// beside the benchmark aggregate in one process) and exit without running the collision.
    #[arg(long, value_name = "FILE")]
    write_scene: Option<PathBuf>,
    /// Run even when the pebbles are far from rest (e.g. a bare BCCA, contacts at zero
    /// overlap): the summary warns with the energy they release. Better: `aggregate-gen relax`.
    #[arg(long)]
    allow_unrelaxed: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run(&args),
        Command::TestPebble(args) => test_pebble(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e @ CollisionError::Interrupted { signal_number, .. }) => {
            eprintln!("collision-sim: {e}");
            let code = jkr_contact::checkpoint::signal_exit_code(signal_number);
            ExitCode::from(u8::try_from(code).unwrap_or(1))
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn default_out(args: &RunArgs) -> PathBuf {
    let stem = args
        .pebble
        .file_stem()
        .map_or("pebble".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from("collision-runs").join(format!("{stem}-v0-{}-seed-{}", args.v0_cm_s, args.seed))
}

fn run(args: &RunArgs) -> Result<(), CollisionError> {
    let params = CollisionParams {
        v0_cm_s: args.v0_cm_s,
        seed: args.seed,
        k_n: args.k_n,
        dt_over_tc: args.dt_over_tc,
        gap_over_r0: args.gap_over_r0,
        stop: StopRule {
            check_every_tc: args.check_every_tc,
            settle_window_tc: args.settle_window_tc,
            settle_v_rel_frac: args.settle_v_frac,
            contact_change_tol: args.contact_tol,
            separation_window_tc: args.separation_window_tc,
            max_steps: args.max_steps,
        },
        snapshots: args.vtk,
        allow_unrelaxed: args.allow_unrelaxed,
    };
    // Bad parameters fail before any file is read.
    params.validate()?;
    if let Some(t) = args.vtk_every_tc {
        collision_sim::movie::check_every_tc(t, args.dt_over_tc, args.max_steps)?;
    }
    jkr_contact::checkpoint::CheckpointClock::new(args.checkpoint_every_s, None, 0)?;
    if let Some(path) = &args.write_scene {
        return write_scene(args, params, path);
    }
    let out_dir = args.out.clone().unwrap_or_else(|| default_out(args));
    if let Some(summary) = finished_run(&out_dir) {
        if !args.force {
            eprintln!(
                "skip: {} already holds a finished run (use --force to overwrite)",
                out_dir.display()
            );
            if args.json {
                let text = std::fs::read_to_string(&summary).map_err(|e| CollisionError::Io {
                    path: summary.clone(),
                    source: e,
                })?;
                jkr_contact::out!("{text}");
            }
            return stored_validity(&summary, &out_dir);
        }
    }
    let mut run = collision_run(args, params)?;
    if let Some(w) = run.initial_warning() {
        log(&format!("warning: {w}"));
    }
    if let Some(every_tc) = args.vtk_every_tc {
        run = run.with_movie(MovieOptions {
            every_tc,
            run_dir: out_dir.clone(),
        })?;
    }
    let n = run.scene().state.positions_cm.len();
    log(&format!(
        "collision-sim: {} monomers, v0 = {} cm/s, dt = {:.3e} s, seed {}, {} rayon threads -> {}",
        n,
        args.v0_cm_s,
        run.dt_s(),
        args.seed,
        rayon::current_num_threads(),
        out_dir.display()
    ));
    let mut reporter = Reporter::new(args.max_steps);
    let checkpoints = CheckpointOptions {
        every_s: args.checkpoint_every_s,
        every_steps: args.checkpoint_every_steps,
        force: args.force,
        interrupt_at_step: None,
    };
    let out = run.run_checkpointed(&out_dir, &checkpoints, |p| reporter.update(p), log);
    reporter.finish();
    let out = out?;
    let opts = OutputOptions {
        force: args.force,
        vtk: args.vtk,
        figure: !args.no_figure,
    };
    write_outputs(&out, &out_dir, &opts)?;
    remove_checkpoint(&out_dir)?;
    let r = &out.result;
    log(&format!(
        "done: {} ({:?}) after {} steps, {:.1} s; a = {:.4e} cm, r_p = {:.4e} cm, a/r_p = {:.4}, \
         N_con = {}; momentum error {:.2e}, energy error {:.2e}",
        r.outcome,
        r.stop_reason,
        r.steps,
        r.wall_s,
        r.measurements.a_cm,
        r.measurements.r_p_cm,
        r.measurements.a_over_rp,
        r.measurements.n_con,
        r.momentum_error,
        r.energy_error
    ));
    if args.json {
        let text = serde_json::to_string(r).map_err(|e| CollisionError::Io {
            path: out_dir.join("summary.json"),
            source: e.into(),
        })?;
        jkr_contact::outln!("{text}");
    }
    match &r.invalid_reason {
        Some(reason) => Err(CollisionError::Invalid {
            dir: out_dir,
            reason: reason.clone(),
        }),
        None => Ok(()),
    }
}

/// A skipped folder's stored run: an invalid one (summary.json `"valid": false`) fails again.
fn stored_validity(summary: &std::path::Path, dir: &std::path::Path) -> Result<(), CollisionError> {
    let text = std::fs::read_to_string(summary).map_err(|e| CollisionError::Io {
        path: summary.to_path_buf(),
        source: e,
    })?;
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    if v.get("valid") == Some(&serde_json::Value::Bool(false)) {
        let reason = v["invalid_reason"]
            .as_str()
            .unwrap_or("unknown")
            .to_string();
        return Err(CollisionError::Invalid {
            dir: dir.to_path_buf(),
            reason,
        });
    }
    Ok(())
}

/// The collision of `--pebble` with `--pebble-b` (or a copy of `--pebble`).
fn collision_run(args: &RunArgs, params: CollisionParams) -> Result<CollisionRun, CollisionError> {
    let a = Aggregate::read(&args.pebble)?;
    let mut files = vec![args.pebble.display().to_string()];
    let b = match &args.pebble_b {
        Some(p) => {
            files.push(p.display().to_string());
            Some(Aggregate::read(p)?)
        }
        None => None,
    };
    Ok(CollisionRun::new_pair(&a, b.as_ref().unwrap_or(&a), params)?.with_pebble_files(files))
}

/// `--write-scene`: the initial state as a jkr-contact engine state, written atomically (a
/// temporary file beside `path`, renamed into place).
fn write_scene(
    args: &RunArgs,
    params: CollisionParams,
    path: &std::path::Path,
) -> Result<(), CollisionError> {
    let run = collision_run(args, params)?;
    let state = run.scene().state_file();
    let bytes = serde_json::to_vec(&state).map_err(|e| CollisionError::Io {
        path: path.to_path_buf(),
        source: e.into(),
    })?;
    jkr_contact::io::write_atomically(path, &bytes)?;
    log(&format!(
        "collision-sim: wrote the initial state of {} monomers ({} contacts, v0 = {} cm/s, \
         seed {}) to {}",
        state.state.positions_cm.len(),
        state.state.contacts.len(),
        args.v0_cm_s,
        args.seed,
        path.display()
    ));
    Ok(())
}

fn log(line: &str) {
    eprintln!("{line}");
}

/// indicatif bar on a terminal, a plain log line every 10 s otherwise.
struct Reporter {
    bar: Option<indicatif::ProgressBar>,
    last: Instant,
    touched: bool,
}

impl Reporter {
    fn new(max_steps: u64) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(max_steps);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:30}] {pos}/{len} steps {msg}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        Self {
            bar,
            last: Instant::now(),
            touched: false,
        }
    }

    fn update(&mut self, p: &Progress) {
        let s = &p.sample;
        let msg = format!(
            "connections {} ({:.4}), cross {}, points {}, v_sep {:.3e} cm/s",
            s.n_connections,
            s.connections_rel,
            s.n_cross_contacts,
            s.n_contact_points,
            s.v_sep_cm_s
        );
        if let Some(b) = &self.bar {
            b.set_position(s.step);
            b.set_message(msg);
            return;
        }
        let first_touch = !self.touched && s.n_cross_contacts > 0;
        self.touched |= first_touch;
        if first_touch || self.last.elapsed() >= Duration::from_secs(10) {
            self.last = Instant::now();
            log(&format!("step {}/{}: {msg}", s.step, p.max_steps));
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
