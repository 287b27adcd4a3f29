//! The project's result folders as data: a collision run folder (`collision-sim run`,
//! docs/collisions.md) and a sweep folder (`cargo xtask sweep`, docs/sweep.md).

use std::io::ErrorKind;
use std::path::{Path, PathBuf};

use crate::error::ReadError;
use crate::table::Table;

/// One finished collision: `summary.json`, `contact_points.csv`, `connections.csv`.
#[derive(Debug, Clone)]
pub struct CollisionRun {
    /// `summary.json` as written by collision-sim.
    pub summary: serde_json::Value,
    /// `contact_points.csv`: columns i, j, x_cm, y_cm, z_cm.
    pub contact_points: Table,
    /// `connections.csv`: the connection time series (paper Fig. 5).
    pub connections: Table,
}

/// The points table of a sweep (`results/points.csv`) and its fits (`results/fits.json`).
#[derive(Debug, Clone)]
pub struct SweepResults {
    /// The file the table came from.
    pub points_path: PathBuf,
    /// One row per collision point, every measurement.
    pub points: Table,
    /// `fits.json` beside it, when the report wrote one.
    pub fits: Option<serde_json::Value>,
}

/// Reads a JSON file into a value. Errors: unreadable (`Io`) or not JSON (`Format`).
pub fn read_json(path: &Path) -> Result<serde_json::Value, ReadError> {
    let bytes = std::fs::read(path).map_err(|e| ReadError::io(path, e))?;
    serde_json::from_slice(&bytes)
        .map_err(|e| ReadError::format(path, format!("malformed JSON: {e}")))
}

/// An `Io` error when `dir` is not a readable folder.
fn require_dir(dir: &Path) -> Result<(), ReadError> {
    let meta = std::fs::metadata(dir).map_err(|e| ReadError::io(dir, e))?;
    if meta.is_dir() {
        Ok(())
    } else {
        Err(ReadError::io(
            dir,
            std::io::Error::new(ErrorKind::NotADirectory, "not a folder"),
        ))
    }
}

impl CollisionRun {
    /// Reads the run folder `dir` (a folder `collision-sim run --out` wrote).
    pub fn read(dir: &Path) -> Result<Self, ReadError> {
        require_dir(dir)?;
        Ok(Self {
            summary: read_json(&dir.join("summary.json"))?,
            contact_points: Table::read_csv(&dir.join("contact_points.csv"))?,
            connections: Table::read_csv(&dir.join("connections.csv"))?,
        })
    }
}

impl SweepResults {
    /// Where the points table of `path` is: `path` itself when it is a file, else
    /// `path/results/points.csv` (a preset folder) or `path/points.csv` (its results folder).
    pub fn locate(path: &Path) -> Result<PathBuf, ReadError> {
        let meta = std::fs::metadata(path).map_err(|e| ReadError::io(path, e))?;
        if meta.is_file() {
            return Ok(path.to_path_buf());
        }
        let tries = [
            path.join("results").join("points.csv"),
            path.join("points.csv"),
        ];
        tries.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
            ReadError::io(
                path,
                std::io::Error::new(
                    ErrorKind::NotFound,
                    format!(
                        "no points table: neither {} nor {} exists (a sweep writes it at the \
                         report stage)",
                        tries[0].display(),
                        tries[1].display()
                    ),
                ),
            )
        })
    }

    /// Reads the points table of a sweep folder (see [`SweepResults::locate`]).
    pub fn read(path: &Path) -> Result<Self, ReadError> {
        let points_path = Self::locate(path)?;
        let points = Table::read_csv(&points_path)?;
        let fits_path = points_path.with_file_name("fits.json");
        let fits = if fits_path.is_file() {
            Some(read_json(&fits_path)?)
        } else {
            None
        };
        Ok(Self {
            points_path,
            points,
            fits,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::Column;

    #[test]
    fn a_sweep_table_is_found_from_the_preset_or_results_folder() {
        let dir = tempfile::tempdir().unwrap();
        let results = dir.path().join("results");
        std::fs::create_dir(&results).unwrap();
        std::fs::write(results.join("points.csv"), "id,v0_cm_s\np1,300\n").unwrap();
        std::fs::write(results.join("fits.json"), r#"{"c": {"best": 1.5}}"#).unwrap();
        for p in [dir.path(), results.as_path(), &results.join("points.csv")] {
            let s = SweepResults::read(p).unwrap();
            assert_eq!(s.points.column("v0_cm_s"), Some(&Column::Int(vec![300])));
            assert_eq!(s.fits.as_ref().unwrap()["c"]["best"], 1.5);
        }
    }

    #[test]
    fn a_folder_without_a_table_is_an_io_error_naming_both_tries() {
        let dir = tempfile::tempdir().unwrap();
        let e = SweepResults::read(dir.path()).unwrap_err();
        assert!(matches!(e, ReadError::Io { .. }));
        let msg = e.to_string();
        assert!(
            msg.contains("results/points.csv") && msg.contains("report stage"),
            "{msg}"
        );
    }

    #[test]
    fn a_collision_run_needs_its_three_files() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join("summary.json"), r#"{"outcome": "sticking"}"#).unwrap();
        std::fs::write(
            d.join("contact_points.csv"),
            "i,j,x_cm,y_cm,z_cm\n0,1,0,0,0\n",
        )
        .unwrap();
        let e = CollisionRun::read(d).unwrap_err();
        assert!(e.to_string().contains("connections.csv"), "{e}");
        std::fs::write(d.join("connections.csv"), "t_s,n\n0,1\n").unwrap();
        let run = CollisionRun::read(d).unwrap();
        assert_eq!(run.summary["outcome"], "sticking");
        assert_eq!(run.contact_points.rows(), 1);
        // A truncated summary is a format error, not an I/O error.
        std::fs::write(d.join("summary.json"), r#"{"outcome": "#).unwrap();
        assert!(matches!(
            CollisionRun::read(d).unwrap_err(),
            ReadError::Format { .. }
        ));
    }
}
