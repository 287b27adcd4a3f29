//! `cargo xtask test`: the README's test command (what `.ci/run` runs after fmt and clippy).
//!
//! In order: the external tools the cross-check tests need (VTK's Python package, LAMMPS'
//! `lmp`), then `cargo test --workspace` with `PEBBLE_REQUIRE_TOOLS=1` (a missing tool fails a
//! cross-check instead of skipping it), then the Python module's tests ([`crate::python_test`])
//! and the real single-node Slurm check ([`crate::slurm_check`]). `--skip python,slurm` leaves
//! parts out on a machine that cannot run them (no root for Slurm); CI skips nothing.

use std::process::Command;

use clap::{Args, ValueEnum};

/// A part of the test run that can be left out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Part {
    /// Installing VTK's Python package and LAMMPS when missing (the cross-checks then fail).
    Tools,
    /// `cargo xtask python-test`.
    Python,
    /// `cargo xtask slurm-check` (needs root).
    Slurm,
}

/// Options of `cargo xtask test`.
#[derive(Args, Debug)]
pub struct TestArgs {
    /// Parts to leave out, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub skip: Vec<Part>,
}

fn status(what: &str, cmd: &mut Command) -> Result<(), String> {
    eprintln!("xtask test: {what}");
    let st = cmd
        .status()
        .map_err(|e| format!("{what}: cannot start: {e}"))?;
    if st.success() {
        Ok(())
    } else {
        Err(format!("{what}: failed ({st})"))
    }
}

/// VTK for Python (`python3 -m pip install vtk`) and LAMMPS (`apt-get install lammps`) when
/// missing: the read-back and LAMMPS cross-checks need them.
fn install_tools() -> Result<(), String> {
    let has_vtk = Command::new("python3")
        .args(["-c", "import vtkmodules.vtkIOXML"])
        .status()
        .is_ok_and(|s| s.success());
    if !has_vtk {
        status(
            "installing VTK for Python (pip install vtk)",
            Command::new("python3").args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                "vtk",
            ]),
        )?;
    }
    if crate::bench::on_path("lmp").is_none() {
        status(
            "installing LAMMPS (apt-get install lammps)",
            Command::new("sh").args([
                "-c",
                "apt-get install -y -qq lammps || (apt-get update -qq && apt-get install -y -qq lammps)",
            ]),
        )
        .map_err(|e| format!("{e}: install LAMMPS as root, or pass --skip tools"))?;
    }
    Ok(())
}

/// Runs the parts in order and stops at the first failure.
pub fn run(a: &TestArgs) -> Result<(), String> {
    let t0 = std::time::Instant::now();
    if !a.skip.contains(&Part::Tools) {
        install_tools()?;
    }
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut test = Command::new(&cargo);
    test.args(["test", "--workspace"]);
    if !a.skip.contains(&Part::Tools) {
        test.env("PEBBLE_REQUIRE_TOOLS", "1");
    }
    status("cargo test --workspace", &mut test)?;
    if !a.skip.contains(&Part::Python) {
        eprintln!("xtask test: python-test");
        crate::python_test::run_python_test(&Default::default())?;
    }
    if !a.skip.contains(&Part::Slurm) {
        eprintln!("xtask test: slurm-check");
        crate::slurm_check::run(crate::slurm_check::SlurmCheckArgs {
            work: "target/slurm-check".into(),
            timeout_s: 300,
            no_install: false,
        })?;
    }
    eprintln!(
        "xtask test: all parts passed in {:.0} s",
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
