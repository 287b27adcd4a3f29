//! `--merge`: the report from a results folder that shards filled, once every point is there.

use std::path::Path;

use super::super::config::ConfigSource;
use super::super::grid::{Grid, Point};
use super::super::lock::{Lock, MERGE_TAG};
use super::super::progress::Progress;
use super::super::records::{check_point, Stored};
use super::super::report;
use super::super::stages::Stages;
use super::super::store::Store;
use super::options::{Outcome, SweepError};
use super::pool::with_threads;

/// `cargo xtask sweep --merge`: the report from a folder that shards filled.
pub fn run_merge(
    out: &Path,
    quiet: bool,
    threads: Option<usize>,
    stages: &dyn Stages,
) -> Result<Outcome, SweepError> {
    let (store, _manifest) = Store::open_existing(out)?;
    let lock = Lock::acquire(out, MERGE_TAG)?;
    let src = ConfigSource::locate(&store.config_path().display().to_string())?;
    let cfg = src.parse()?;
    let progress = Progress::new(Some(&store.log_path()), quiet).map_err(SweepError::Log)?;
    for note in &lock.taken_over {
        progress.line(note);
    }
    let grid = Grid::new(&cfg);
    let mut missing: Vec<&Point> = Vec::new();
    for p in &grid.points {
        match check_point(&store, p) {
            Stored::Valid(_) => {}
            Stored::Missing => missing.push(p),
            Stored::Invalid(reason) => {
                return Err(SweepError::Unverified {
                    dir: out.to_path_buf(),
                    id: p.id(),
                    reason,
                })
            }
        }
    }
    if let Some(first) = missing.first() {
        return Err(SweepError::Incomplete {
            dir: out.to_path_buf(),
            missing: missing.len(),
            total: grid.points.len(),
            first: first.id(),
        });
    }
    progress.line(&format!(
        "merge: all {} points of '{}' present in {}",
        grid.points.len(),
        cfg.name,
        out.display()
    ));
    let summary = with_threads(threads, || {
        report::build(&store, &cfg, &grid, stages, &progress)
    })?
    .map_err(SweepError::Report)?;
    Ok(Outcome::Report(summary))
}
