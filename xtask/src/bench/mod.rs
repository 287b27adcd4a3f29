//! `cargo xtask bench`: the engine and model suites into `docs/performance.md` (no
//! subcommand, [`suites`]), and the comparisons with LAMMPS as subcommands: `vs-lammps` (side
//! by side on one aggregate) and `scaling` (cost per monomer-step against size, in time or with
//! `--instructions` under callgrind), and `threads` (the engine's thread scaling,
//! [`threads`]). The aggregates come from aggregate-gen (`data.rs`), the
//! LAMMPS input is `xtask/lammps/in.aggregate`; see docs/performance.md.

mod data;
mod engine;
mod instructions;
mod lammps;
mod scaling;
mod stats;
pub mod suites;
mod threads;
mod vs_lammps;

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

pub(crate) use engine::on_path;
pub use suites::{flatten, splice, workspace_root, BenchError, Row, Suite, BEGIN, END, SUITES};
pub use threads::{ThreadCounts, ThreadsArgs};

/// `cargo xtask bench`'s command line.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Print the results as JSON on stdout.
    #[arg(long, global = true)]
    pub json: bool,
    /// Short runs (smaller sizes, fewer repetitions).
    #[arg(long, global = true)]
    pub quick: bool,
    /// The LAMMPS comparisons; without one, the engine and model suites.
    #[command(subcommand)]
    pub mode: Option<Mode>,
    /// Old spelling of the LAMMPS modes: `--vs-lammps -- [--scaling N1,N2,...] [options]`.
    #[arg(long, hide = true)]
    pub vs_lammps: bool,
    /// The old spelling's options (after `--`).
    #[arg(last = true, hide = true, requires = "vs_lammps")]
    pub vs_lammps_args: Vec<String>,
}

/// The LAMMPS comparisons (issue 8) and the engine's thread scaling (issue 19).
#[derive(Debug, Clone, PartialEq, Subcommand)]
pub enum Mode {
    /// Our engine and LAMMPS side by side on the same data file, alternating (LAMMPS:
    /// `apt-get install lammps`, and `openmpi-bin` for two ranks).
    VsLammps(VsLammpsArgs),
    /// Cost per monomer-step against the monomer count, both codes (one aggregate per size).
    Scaling(ScalingArgs),
    /// Engine speed and speed-up over one thread per rayon thread count, and whether the
    /// final states are bit-identical (no LAMMPS).
    Threads(ThreadsArgs),
}

/// Options of `bench vs-lammps`.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct VsLammpsArgs {
    /// LAMMPS data file (atom_style sphere, units si, ice monomers) [default: the generated
    /// 16384-monomer aggregate, cached in $TMPDIR/lmpbench].
    #[arg(long, value_name = "FILE")]
    pub data: Option<PathBuf>,
    /// Timed steps per run [default: 1000, with --quick 300].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: Option<u64>,
    /// Alternating repetitions [default: 3, with --quick 2].
    #[arg(long, value_name = "N", value_parser = parse_count)]
    pub reps: Option<usize>,
    /// Skip the two-thread / two-rank runs.
    #[arg(long = "no-2t")]
    pub no_2t: bool,
}

/// Options of `bench scaling`.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct ScalingArgs {
    /// Two or more monomer counts, powers of two (the aggregates are BCCA), e.g.
    /// 2048,16384,131072; generated once into $TMPDIR/lmpbench (about a minute per 16k).
    #[arg(long, value_name = "N1,N2,...", required = true, value_parser = parse_sizes)]
    pub sizes: Sizes,
    /// Alternating repetitions of the timed runs [default: 3, with --quick 2].
    #[arg(long, value_name = "N", value_parser = parse_count, conflicts_with = "instructions")]
    pub reps: Option<usize>,
    /// Count instructions per monomer-step under valgrind's callgrind instead of timing
    /// (`apt-get install valgrind`).
    #[arg(long)]
    pub instructions: bool,
}

/// The monomer counts of `bench scaling`.
#[derive(Debug, Clone, PartialEq)]
pub struct Sizes(pub Vec<usize>);

fn parse_count(s: &str) -> Result<usize, String> {
    s.parse::<usize>()
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| format!("{s}: allowed a count >= 1"))
}

fn parse_sizes(s: &str) -> Result<Sizes, String> {
    let sizes = s
        .split(',')
        .map(|x| {
            x.trim()
                .parse::<usize>()
                .map_err(|_| format!("{x:?} is not a monomer count"))
                .and_then(data::check_monomers)
        })
        .collect::<Result<Vec<_>, _>>()?;
    if sizes.len() < 2 {
        return Err("allowed two or more comma-separated monomer counts".into());
    }
    Ok(Sizes(sizes))
}

/// Only the LAMMPS modes, to parse the old `--vs-lammps -- ...` options with the same rules.
#[derive(Debug, Parser)]
#[command(name = "cargo xtask bench --vs-lammps --")]
struct Legacy {
    #[command(subcommand)]
    mode: Mode,
}

/// The mode of the old spelling's options: `--scaling LIST` becomes `scaling --sizes LIST`,
/// anything else is `vs-lammps`.
fn legacy_mode(extra: &[String]) -> Result<Mode, String> {
    let mut argv = vec![String::from("bench")];
    if extra.iter().any(|a| a == "--scaling") {
        argv.push("scaling".into());
        argv.extend(extra.iter().map(|a| match a.as_str() {
            "--scaling" => "--sizes".to_string(),
            _ => a.clone(),
        }));
    } else {
        argv.push("vs-lammps".into());
        argv.extend(extra.iter().cloned());
    }
    Legacy::try_parse_from(argv)
        .map(|l| l.mode)
        .map_err(|e| e.to_string())
}

/// The mode a command line asks for, the old spelling translated (`None`: the suites).
fn resolve_mode(a: &BenchArgs) -> Result<Option<Mode>, String> {
    match (&a.mode, a.vs_lammps) {
        (Some(_), true) => Err("--vs-lammps is the old spelling of the subcommands: use \
                                one or the other"
            .into()),
        (m, false) => Ok(m.clone()),
        (None, true) => legacy_mode(&a.vs_lammps_args).map(Some),
    }
}

/// Runs `cargo xtask bench` as the command line says.
pub fn run(a: BenchArgs) -> Result<(), String> {
    match resolve_mode(&a)? {
        None => suites::run(a.quick, a.json)
            .map(|_| ())
            .map_err(|e| e.to_string()),
        Some(m) => run_mode(&m, a.quick, a.json),
    }
}

fn run_mode(mode: &Mode, quick: bool, json: bool) -> Result<(), String> {
    let root = workspace_root();
    let cache = data::cache_dir();
    let lmp = engine::on_path("lmp");
    let mpirun = engine::on_path("mpirun");
    if lmp.is_none() && !matches!(mode, Mode::Threads(_)) {
        eprintln!("bench: {}; timing our engine only", lammps::INSTALL_HINT);
    }
    let lammps = lmp.as_deref().map(|lmp| lammps::Lammps {
        lmp,
        mpirun: mpirun.as_deref(),
    });
    let default_reps = if quick { 2 } else { 3 };
    match mode {
        Mode::VsLammps(v) => {
            let data = match &v.data {
                Some(d) => d.clone(),
                None => data::generated_data_file(data::DEFAULT_MONOMERS, &cache)?,
            };
            let o = vs_lammps::Options {
                data,
                steps: v.steps.unwrap_or(if quick { 300 } else { 1000 }),
                reps: v.reps.unwrap_or(default_reps),
                two: !v.no_2t,
            };
            let bin = engine::engine_binary(&root)?;
            vs_lammps::run(&o, &bin, lammps, json).map(|_| ())
        }
        Mode::Scaling(s) => {
            let valgrind = if s.instructions {
                Some(instructions::valgrind()?)
            } else {
                None
            };
            let bin = engine::engine_binary(&root)?;
            let tdir = tempfile::tempdir().map_err(|e| e.to_string())?;
            let inputs = data::scaling_inputs(&s.sizes.0, &cache, tdir.path())?;
            match valgrind {
                Some(vg) => {
                    instructions::run(&inputs, &vg, &bin, lmp.as_deref(), json, tdir.path())
                }
                None => scaling::run(
                    &inputs,
                    s.reps.unwrap_or(default_reps),
                    &bin,
                    lammps,
                    json,
                    tdir.path(),
                ),
            }
            .map(|_| ())
        }
        Mode::Threads(t) => {
            let bin = engine::engine_binary(&root)?;
            threads::run(t, quick, &bin, json).map(|_| ())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[derive(Debug, Parser)]
    struct Cli {
        #[command(subcommand)]
        cmd: Top,
    }

    #[derive(Debug, Subcommand)]
    enum Top {
        Bench(BenchArgs),
    }

    fn parse(args: &str) -> Result<BenchArgs, String> {
        let argv = std::iter::once("xtask").chain(args.split_whitespace());
        Cli::try_parse_from(argv)
            .map(|c| match c.cmd {
                Top::Bench(b) => b,
            })
            .map_err(|e| e.to_string())
    }

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn plain_bench_runs_the_suites() {
        let a = parse("bench --quick --json").unwrap();
        assert!(a.quick && a.json && a.mode.is_none() && !a.vs_lammps);
    }

    #[test]
    fn vs_lammps_options() {
        let a = parse("bench vs-lammps --steps 50 --no-2t --json").unwrap();
        assert!(a.json);
        let Some(Mode::VsLammps(v)) = a.mode else {
            panic!("{:?}", a.mode)
        };
        assert_eq!((v.steps, v.reps, v.no_2t), (Some(50), None, true));
        for bad in [
            "bench vs-lammps --steps 0",
            "bench vs-lammps --reps 0",
            "bench vs-lammps --bogus",
            "bench vs-lammps --instructions",
            "bench vs-lammps --sizes 2048,4096",
        ] {
            assert!(parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn scaling_options() {
        let a = parse("bench scaling --sizes 2048,16384,131072 --reps 2").unwrap();
        let Some(Mode::Scaling(s)) = a.mode else {
            panic!("{:?}", a.mode)
        };
        assert_eq!(s.sizes, Sizes(vec![2048, 16384, 131072]));
        assert_eq!((s.reps, s.instructions), (Some(2), false));
        let a = parse("bench scaling --sizes 2048,4096 --instructions").unwrap();
        assert!(matches!(
            a.mode,
            Some(Mode::Scaling(ScalingArgs {
                instructions: true,
                ..
            }))
        ));
        // Instructions are counted once per size: --reps does not apply.
        assert!(parse("bench scaling --sizes 2048,4096 --instructions --reps 2").is_err());
        assert!(
            parse("bench scaling --reps 2").is_err(),
            "--sizes is required"
        );
        // Instructions are counted only against size.
        assert!(parse("bench --instructions").is_err());
        for bad in ["2048", "2048,abc", "2000,4096", "128,2048", "2048,,4096"] {
            let e = parse(&format!("bench scaling --sizes {bad}")).unwrap_err();
            assert!(e.contains("--sizes"), "{bad}: {e}");
        }
        let e = parse("bench scaling --sizes 2000,4096").unwrap_err();
        assert!(e.contains("1024 or 2048"), "{e}");
    }

    #[test]
    fn threads_options() {
        let a = parse("bench threads").unwrap();
        let Some(Mode::Threads(t)) = a.mode else {
            panic!("{:?}", a.mode)
        };
        assert_eq!(
            t,
            ThreadsArgs {
                monomers: 137_000,
                threads: ThreadCounts(vec![1, 2, 4, 8, 16]),
                steps: None
            }
        );
        let a = parse("bench threads --monomers 8192 --threads 1,2,3 --steps 40 --json").unwrap();
        assert!(a.json);
        let Some(Mode::Threads(t)) = a.mode else {
            panic!("{:?}", a.mode)
        };
        assert_eq!(
            (t.monomers, t.threads.0, t.steps),
            (8192, vec![1, 2, 3], Some(40))
        );
        for bad in [
            "bench threads --monomers 1",
            "bench threads --monomers 0",
            "bench threads --monomers 10000001",
            "bench threads --monomers x",
            "bench threads --steps 0",
            "bench threads --threads 2,4",
            "bench threads --threads 1,0",
            "bench threads --threads 1,1",
            "bench threads --threads 1,",
            "bench threads --sizes 2048,4096",
            "bench threads --instructions",
        ] {
            assert!(parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_old_spelling_still_parses() {
        let a = parse("bench --vs-lammps -- --steps 100 --reps 1").unwrap();
        assert_eq!(
            legacy_mode(&a.vs_lammps_args).unwrap(),
            Mode::VsLammps(VsLammpsArgs {
                data: None,
                steps: Some(100),
                reps: Some(1),
                no_2t: false
            })
        );
        let a = parse("bench --vs-lammps --json -- --scaling 2048,4096 --instructions").unwrap();
        assert!(a.json);
        assert_eq!(
            legacy_mode(&a.vs_lammps_args).unwrap(),
            Mode::Scaling(ScalingArgs {
                sizes: Sizes(vec![2048, 4096]),
                reps: None,
                instructions: true
            })
        );
        assert!(legacy_mode(&["--instructions".into()]).is_err());
        assert!(legacy_mode(&["--bogus".into()]).is_err());
        assert!(parse("bench vs-lammps --vs-lammps").is_err());
        let a = parse("bench --vs-lammps vs-lammps").unwrap();
        assert!(resolve_mode(&a).is_err());
        let a = parse("bench --vs-lammps").unwrap();
        assert!(matches!(resolve_mode(&a), Ok(Some(Mode::VsLammps(_)))));
        assert_eq!(resolve_mode(&parse("bench").unwrap()), Ok(None));
        assert!(parse("bench -- --steps 3").is_err(), "needs --vs-lammps");
    }
}
