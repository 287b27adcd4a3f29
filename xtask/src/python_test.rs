//! `cargo xtask python-test`: builds the `pebble_contact` wheel (maturin, into target/wheels),
//! installs it into a venv under target/, and runs the pytest suite of `python/tests` against
//! the CLI binaries of the same checkout (docs/python.md).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use crate::sweep::config::ConfigSource;
use crate::sweep::grid::Shard;
use crate::sweep::runner::{self, RunOptions};
use crate::sweep::stages::CrateStages;

/// Options of `cargo xtask python-test`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct PythonTestArgs {
    /// Python interpreter that makes the venv (3.9 or newer) [default: python3].
    #[arg(long, value_name = "PYTHON")]
    pub python: Option<String>,
    /// Skip `cargo clippy -p pebble-contact-python --features python` (the bindings are not
    /// part of the workspace's default clippy run, which needs no Python).
    #[arg(long)]
    pub no_clippy: bool,
    /// Extra arguments for pytest (e.g. `-- -k comet -x`).
    #[arg(last = true)]
    pub pytest_args: Vec<String>,
}

/// The workspace root (xtask lives one folder below it).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Runs `cmd`, echoing it; an error names the command and its exit status.
fn run(cmd: &mut Command) -> Result<(), String> {
    let shown = format!("{cmd:?}").replace('"', "");
    eprintln!("python-test: {shown}");
    let status = cmd
        .status()
        .map_err(|e| format!("cannot start {shown}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{shown} failed ({status})"))
    }
}

/// `python` as a checked interpreter: it runs and is Python 3.9 or newer.
fn check_python(python: &str) -> Result<(), String> {
    let out = Command::new(python)
        .args([
            "-c",
            "import sys; print('%d.%d' % sys.version_info[:2]); sys.exit(sys.version_info < (3, 9))",
        ])
        .output()
        .map_err(|e| {
            format!(
                "cannot run '{python}' ({e}): python-test needs Python 3.9 or newer with the venv \
                 module (Debian: apt-get install python3 python3-venv; or pass --python PATH)"
            )
        })?;
    let version = String::from_utf8_lossy(&out.stdout).trim().to_string();
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "'{python}' is Python {version}: python-test needs 3.9 or newer (pass --python PATH)"
        ))
    }
}

/// The smoke sweep the reader tests open (resumable: a finished one reruns as a no-op).
fn smoke_sweep(out: &Path) -> Result<(), String> {
    let src = ConfigSource::locate("smoke").map_err(|e| e.to_string())?;
    let cfg = src.parse().map_err(|e| e.to_string())?;
    let opts = RunOptions {
        out: out.to_path_buf(),
        shard: Shard::ALL,
        force: true,
        yes: true,
        threads: None,
        quiet: true,
        prepare_only: false,
    };
    eprintln!("python-test: smoke sweep into {}", out.display());
    runner::run_sweep(&src, &cfg, &opts, &CrateStages).map_err(|e| e.to_string())?;
    Ok(())
}

/// Builds, installs and tests the wheel; `Err` on any failure (the caller exits non-zero).
pub fn run_python_test(args: &PythonTestArgs) -> Result<(), String> {
    let start = Instant::now();
    let root = root();
    let target = root.join("target");
    let python = args.python.clone().unwrap_or_else(|| "python3".into());
    check_python(&python)?;
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());

    // The CLIs the tests compare with, from this checkout (dev profile, as `cargo test`).
    run(Command::new(&cargo).current_dir(&root).args([
        "build",
        "-p",
        "contact-model",
        "-p",
        "comet67p",
        "-p",
        "collision-sim",
        "-p",
        "jkr-contact",
        "--bins",
    ]))?;
    if !args.no_clippy {
        run(Command::new(&cargo).current_dir(&root).args([
            "clippy",
            "-p",
            "pebble-contact-python",
            "--features",
            "python",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ]))?;
    }

    let venv = target.join("python-venv");
    let bin = venv.join("bin");
    if !bin.join("python").exists() {
        run(Command::new(&python).args(["-m", "venv"]).arg(&venv)).map_err(|e| {
            format!("{e}: python-test needs the venv module (Debian: apt-get install python3-venv)")
        })?;
    }
    let vpy = bin.join("python");
    run(Command::new(&vpy).args([
        "-m",
        "pip",
        "install",
        "--quiet",
        "--disable-pip-version-check",
        "maturin>=1.9,<2",
        "pytest",
        "numpy",
    ]))?;

    let wheels = target.join("wheels");
    if let Ok(entries) = std::fs::read_dir(&wheels) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if name.starts_with("pebble_contact-") && name.ends_with(".whl") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    run(Command::new(bin.join("maturin"))
        .current_dir(&root)
        .args(["build", "--quiet", "-m", "python/Cargo.toml", "--out"])
        .arg(&wheels)
        .env("VIRTUAL_ENV", &venv))?;
    let wheel = std::fs::read_dir(&wheels)
        .map_err(|e| format!("cannot list {}: {e}", wheels.display()))?
        .flatten()
        .map(|e| e.path())
        .find(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("pebble_contact-"))
        })
        .ok_or_else(|| {
            format!(
                "maturin left no pebble_contact wheel in {}",
                wheels.display()
            )
        })?;
    run(Command::new(&vpy)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "--force-reinstall",
            "--no-deps",
        ])
        .arg(&wheel))?;

    let sweep = target.join("python-test").join("sweep-smoke");
    smoke_sweep(&sweep)?;

    // From the root, where no `pebble_contact/` folder shadows the installed wheel.
    run(Command::new(&vpy)
        .current_dir(&root)
        .args(["-m", "pytest", "-q", "python/tests"])
        .args(&args.pytest_args)
        .env("PEBBLE_CONTACT_BIN_DIR", target.join("debug"))
        .env("PEBBLE_CONTACT_SWEEP_DIR", &sweep))?;
    eprintln!(
        "python-test: passed in {:.0} s ({})",
        start.elapsed().as_secs_f64(),
        wheel.display()
    );
    Ok(())
}
