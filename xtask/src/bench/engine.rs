//! Our side of the LAMMPS comparison: the release `jkr-contact` binary, its command lines and
//! its JSON reports, and the engine state of a LAMMPS data file.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// Time step of the comparison (s), as in `xtask/lammps/in.aggregate`.
pub(crate) const DT_S: f64 = 1e-12;

/// The first file called `name` on PATH.
pub(crate) fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// The one-minute load average (NaN where /proc/loadavg is missing).
pub(crate) fn loadavg() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse().ok()))
        .unwrap_or(f64::NAN)
}

/// Builds `jkr-contact` (release) and returns the binary's path.
pub(crate) fn engine_binary(root: &Path) -> Result<PathBuf, String> {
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

/// `jkr-contact bench` arguments for `steps` timed steps of `state` at the comparison's time
/// step on `threads` threads, JSON output.
pub(crate) fn bench_args(state: &Path, steps: u64, threads: usize) -> Vec<String> {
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

/// Runs a `jkr-contact` command (`sub`: its subcommand, for the messages) and parses its JSON
/// output.
pub(crate) fn engine_json(cmd: &mut Command, sub: &str) -> Result<Value, String> {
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

/// The engine state of a LAMMPS data file (aggregate-gen's import: the same monomers,
/// velocities and spins, contacts where the spheres touch, RCM numbering), written to
/// `out`; returns its monomer count.
pub(crate) fn import_state(data: &Path, out: &Path) -> Result<usize, String> {
    let agg = aggregate_gen::read_lammps_data(
        data,
        &jkr_contact::Material::ice(),
        &aggregate_gen::ImportOptions::default(),
    )
    .map_err(|e| format!("{}: {e}", data.display()))?;
    agg.write(out).map_err(|e| e.to_string())?;
    Ok(agg.monomers())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_command_line() {
        // What the side-by-side runs and the callgrind runs pass to jkr-contact.
        let b = bench_args(Path::new("s.json"), 30, 2);
        assert_eq!(
            b.join(" "),
            format!("bench --state s.json --dt-s {DT_S} --steps 30 --threads 2 --json")
        );
    }
}
