//! The aggregates of the LAMMPS comparison, built with aggregate-gen and cached as LAMMPS data
//! files under `$TMPDIR/lmpbench/`: a BCCA of N = 2^k ice monomers (seed 1), compressed in a
//! periodic box to filling factor 0.17 at C_v = 3e-3 without the final relaxation, exported as
//! it lies in its cell (docs/performance.md, LAMMPS comparison). Both codes then see an open
//! body, contacts where the spheres touch (~2.0 per monomer at N = 16384).

use std::path::{Path, PathBuf};

use aggregate_gen::{bcca, compress, write_lammps_data, CompressParams, MAX_BCCA_MONOMERS};
use jkr_contact::Material;

use super::engine::import_state;

/// Monomers of the side-by-side's default aggregate.
pub(crate) const DEFAULT_MONOMERS: usize = 16_384;

/// Smallest aggregate the comparison builds (below it the cell is a few monomers wide).
pub(crate) const MIN_MONOMERS: usize = 256;

/// Seed of the BCCA.
const SEED: u64 = 1;

/// Filling factor of the compressed cell.
const PHI: f64 = 0.17;

/// Dimensionless strain rate of the short compression (the smoke preset's rate; the
/// calibrated 5e-5 would take hours and changes only the structure, not the cost per contact).
const STRAIN_RATE: f64 = 3e-3;

/// Checks that `n` is a monomer count the generator builds (a power of two in range).
pub(crate) fn check_monomers(n: usize) -> Result<usize, String> {
    if n.is_power_of_two() && (MIN_MONOMERS..=MAX_BCCA_MONOMERS).contains(&n) {
        Ok(n)
    } else {
        Err(format!(
            "{n}: allowed a power of two in {MIN_MONOMERS}..={MAX_BCCA_MONOMERS} (the \
             aggregates are BCCA; nearest: {} or {})",
            (n.max(1).next_power_of_two() / 2).max(MIN_MONOMERS),
            n.max(1).next_power_of_two().max(MIN_MONOMERS)
        ))
    }
}

/// File name of the cached aggregate of `n` monomers; it names the whole recipe, so a changed
/// recipe never reads an old file.
pub(crate) fn file_name(n: usize) -> String {
    format!("data.bcca{n}-seed{SEED}-phi{PHI}-cv{STRAIN_RATE}")
}

/// The folder of the cached aggregates: `$TMPDIR/lmpbench` (or `/tmp/lmpbench`).
pub(crate) fn cache_dir() -> PathBuf {
    std::env::var_os("TMPDIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/tmp"))
        .join("lmpbench")
}

/// The aggregate of `n` monomers as a LAMMPS data file in `dir`, generated unless it is there.
pub(crate) fn generated_data_file(n: usize, dir: &Path) -> Result<PathBuf, String> {
    let n = check_monomers(n)?;
    let d = dir.join(file_name(n));
    if d.is_file() {
        return Ok(d);
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    eprintln!(
        "bench: generating {} (BCCA of {n}, seed {SEED}, compressed to phi = {PHI} at C_v = \
         {STRAIN_RATE}; about a minute per 16k monomers)",
        d.display()
    );
    let agg = bcca(n, SEED, &Material::ice()).map_err(|e| format!("bcca: {e}"))?;
    let params = CompressParams {
        strain_rate: STRAIN_RATE,
        relax: None,
        ..CompressParams::new(PHI)
    };
    let (agg, _) = compress(&agg, &params).map_err(|e| format!("compress: {e}"))?;
    // write_lammps_data writes atomically: an interrupted run leaves no file that looks done.
    write_lammps_data(&agg, &d).map_err(|e| format!("{}: {e}", d.display()))?;
    Ok(d)
}

/// One size of a scaling run: the data file (absolute path), its imported engine state and
/// its monomer count.
pub(crate) struct ScalingInput {
    pub data: PathBuf,
    pub state: PathBuf,
    pub monomers: usize,
}

/// The data file of every size in `sizes` (generated into `cache` where missing) and its
/// engine state, imported into `dir`.
pub(crate) fn scaling_inputs(
    sizes: &[usize],
    cache: &Path,
    dir: &Path,
) -> Result<Vec<ScalingInput>, String> {
    sizes
        .iter()
        .map(|&n| {
            let d = generated_data_file(n, cache)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_bcca_powers_of_two() {
        assert_eq!(check_monomers(16_384), Ok(16_384));
        assert_eq!(check_monomers(MIN_MONOMERS), Ok(MIN_MONOMERS));
        let e = check_monomers(16_000).unwrap_err();
        assert!(e.contains("8192 or 16384"), "{e}");
        assert!(check_monomers(128).is_err());
        assert!(check_monomers(0).is_err());
        assert!(check_monomers(MAX_BCCA_MONOMERS * 2).is_err());
    }

    #[test]
    fn file_names_hold_the_recipe() {
        assert_eq!(file_name(2048), "data.bcca2048-seed1-phi0.17-cv0.003");
    }

    #[test]
    fn a_small_aggregate_is_generated_once_and_imports() {
        let dir = tempfile::tempdir().unwrap();
        let d = generated_data_file(MIN_MONOMERS, dir.path()).unwrap();
        let t = std::fs::metadata(&d).unwrap().modified().unwrap();
        assert_eq!(generated_data_file(MIN_MONOMERS, dir.path()).unwrap(), d);
        assert_eq!(std::fs::metadata(&d).unwrap().modified().unwrap(), t);
        let inputs = scaling_inputs(&[MIN_MONOMERS], dir.path(), dir.path()).unwrap();
        assert_eq!(inputs[0].monomers, MIN_MONOMERS);
        assert!(inputs[0].state.is_file());
    }

    /// The generated data file runs in LAMMPS (`lmp` on PATH, Debian's `lammps` package) with
    /// the comparison's input `xtask/lammps/in.aggregate`: it reads every atom and takes the
    /// steps asked for. Skips where `lmp` is missing, except under CI (`CI` set and not
    /// "false" or "0") or with `PEBBLE_REQUIRE_TOOLS=1`, where it fails.
    #[test]
    fn generated_data_runs_in_lammps() {
        let ci = std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false" && v != "0");
        let required = ci || std::env::var("PEBBLE_REQUIRE_TOOLS").is_ok_and(|v| v == "1");
        let Some(lmp) = super::super::engine::on_path("lmp") else {
            assert!(
                !required,
                "required under CI or PEBBLE_REQUIRE_TOOLS=1: {}",
                super::super::lammps::INSTALL_HINT
            );
            eprintln!("skipped: {}", super::super::lammps::INSTALL_HINT);
            return;
        };
        let dir = tempfile::tempdir().unwrap();
        let d = generated_data_file(MIN_MONOMERS, dir.path()).unwrap();
        let lammps = super::super::lammps::Lammps {
            lmp: &lmp,
            mpirun: None,
        };
        let run = lammps.run(1, &d, 20, dir.path()).unwrap();
        assert_eq!(run.atoms, MIN_MONOMERS as u64);
        assert_eq!(run.steps, 20);
        assert!(run.loop_s.is_finite() && run.loop_s >= 0.0, "{run:?}");
    }
}
