//! Running LAMMPS (`lmp`, optionally under `mpirun`) on the repository's input
//! `xtask/lammps/in.aggregate` and reading the summary from its screen output.

use std::path::{Path, PathBuf};
use std::process::Command;

/// How to get LAMMPS when `lmp` is missing.
pub(crate) const INSTALL_HINT: &str = "LAMMPS not found (no `lmp` on PATH): install Debian's \
     package with `apt-get update && apt-get install -y lammps` (it has pair_style granular), \
     and `openmpi-bin` for the two-rank run";

/// The LAMMPS input of the comparison, located at compile time so it works from any cwd.
pub(crate) fn input_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("lammps")
        .join("in.aggregate")
}

/// One LAMMPS run's parsed summary.
#[derive(Debug, Clone, Default)]
pub(crate) struct LammpsRun {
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

impl LammpsRun {
    /// Monomer-steps per second of the timed loop.
    pub(crate) fn rate(&self) -> f64 {
        self.atoms as f64 * self.steps as f64 / self.loop_s
    }
}

/// Parses LAMMPS' screen output (the "Loop time of T on P procs for S steps with N atoms"
/// line, the "% CPU use" line and the per-rank memory line).
pub(crate) fn parse_lammps(out: &str) -> Option<LammpsRun> {
    let mut r = LammpsRun::default();
    let line = out.lines().find(|l| l.starts_with("Loop time of "))?;
    let w: Vec<&str> = line.split_whitespace().collect();
    r.loop_s = w.get(3)?.parse().ok()?;
    r.steps = w.get(8)?.parse().ok()?;
    r.atoms = w.get(11)?.parse().ok()?;
    r.cpu_pct = out
        .lines()
        .find(|l| l.contains("% CPU use"))
        .and_then(|l| l.split('%').next())
        .and_then(|x| x.trim().parse().ok())
        .unwrap_or(f64::NAN);
    // "Per MPI rank memory allocation (min/avg/max) = min | avg | max Mbytes"
    r.mem_mb_per_rank = out
        .lines()
        .find(|l| l.contains("Per MPI rank memory allocation"))
        .and_then(|l| l.rsplit('|').next())
        .and_then(|x| x.split_whitespace().next())
        .and_then(|x| x.parse().ok())
        .unwrap_or(f64::NAN);
    Some(r)
}

/// LAMMPS' arguments for `steps` steps of the input `input` on `data`, no log file.
pub(crate) fn lammps_args(input: &Path, data: &Path, steps: u64) -> Vec<String> {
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

/// Where to find the LAMMPS programs: `lmp`, and `mpirun` for more than one rank.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lammps<'a> {
    /// The `lmp` binary.
    pub lmp: &'a Path,
    /// `mpirun`, if installed.
    pub mpirun: Option<&'a Path>,
}

impl Lammps<'_> {
    /// Runs `steps` steps of `data` on `np` ranks in the working directory `wd`.
    pub(crate) fn run(
        &self,
        np: usize,
        data: &Path,
        steps: u64,
        wd: &Path,
    ) -> Result<LammpsRun, String> {
        let mut cmd = match (np, self.mpirun) {
            (1, _) => Command::new(self.lmp),
            (_, Some(m)) => {
                let mut c = Command::new(m);
                c.args(["--allow-run-as-root", "-np", &np.to_string()])
                    .arg(self.lmp);
                c
            }
            (_, None) => return Err("mpirun not found".into()),
        };
        cmd.current_dir(wd)
            .args(lammps_args(&input_file(), data, steps));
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
        assert!((r.rate() - 16000.0 * 1000.0 / 5.8).abs() < 1e-6);
        assert!(parse_lammps("ERROR: Unknown pair style\n").is_none());
    }

    #[test]
    fn lammps_command_line() {
        // What the side-by-side and the callgrind runs pass to lmp (in.aggregate's variables).
        let a = lammps_args(Path::new("in.aggregate"), Path::new("/d/data.agg"), 20);
        assert_eq!(
            a.join(" "),
            "-in in.aggregate -var data /d/data.agg -var nsteps 20 -var thermoN 20 -log none"
        );
    }

    #[test]
    fn the_input_is_in_the_repository() {
        let f = input_file();
        assert!(f.is_file(), "{}", f.display());
        let text = std::fs::read_to_string(&f).unwrap();
        let lines: Vec<String> = text
            .lines()
            .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
            .collect();
        for line in [
            "pair_style granular",
            "fix integ all nve/sphere",
            "timestep ${dt}",
        ] {
            assert!(lines.iter().any(|l| l == line), "{line}");
        }
    }
}
