//! The sweep's stored records: what a point's `result.json`, a prepared unit's `info.json`
//! and an invocation's `runs/*.json` hold, the connection series file, and their loaders.
//! The runner writes them; the report reads them back (`docs/sweep.md`, "Output layout").

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::grid::{Grid, PebbleKind};
use super::stages::{CollisionMeasure, ConnectionSample, PebbleInfo};
use super::store::{self, Store, StoreError};

/// What `result.json` of one point holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointResult {
    /// Schema version of this file.
    pub schema_version: u32,
    /// Point id (its folder name).
    pub id: String,
    /// Material name.
    pub material: String,
    /// Initial filling factor of the pebbles.
    pub phi_s: f64,
    /// Fiducial or eight-cell pebble.
    pub pebble_kind: PebbleKind,
    /// Pebble id under `pebbles/`.
    pub pebble_id: String,
    /// Collision velocity (cm/s).
    pub v0_cm_s: f64,
    /// Orientation draw.
    pub orientation: u32,
    /// Seed of the random rotation.
    pub seed: u64,
    /// The measurements (deterministic: same seed, same numbers).
    pub measure: CollisionMeasure,
    /// Wall time of the collision (s; machine dependent).
    pub wall_s: f64,
    /// Monomer-steps integrated (monomers x steps).
    pub monomer_steps: f64,
    /// The code that computed the point: a resumed or merged sweep may mix versions, and the
    /// report says so.
    #[serde(default)]
    pub code_version: String,
}

/// What `info.json` of a prepared unit holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PebbleRecord {
    /// Unit id.
    pub id: String,
    /// `bcca`, `compress` or `carve`.
    pub stage: String,
    /// Seed (BCCA only).
    pub seed: Option<u64>,
    /// What the stage reported.
    pub info: PebbleInfo,
}

/// One invocation's cost, in `runs/`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunRecord {
    /// `all` or `KofN`.
    pub shard: String,
    /// Start (unix seconds).
    pub started_unix: u64,
    /// Wall time (s).
    pub wall_s: f64,
    /// Pebble units prepared by this run.
    pub units_prepared: usize,
    /// Points run by this run.
    pub points_run: usize,
    /// Monomer-steps integrated by this run.
    pub monomer_steps: f64,
    /// Threads in the pool.
    pub threads: usize,
}

/// Result schema version written by this code.
pub const POINT_SCHEMA: u32 = 1;

/// The sweep's copy of the connection series (collision-sim's own `connections.csv` has more
/// columns and is its format to change): `step,connections`.
pub const SERIES_FILE: &str = "sweep_connections.csv";

/// Writes the series file.
pub fn write_connections(path: &Path, series: &[ConnectionSample]) -> Result<(), StoreError> {
    let mut text = String::from("step,connections\n");
    for s in series {
        text.push_str(&format!("{},{}\n", s.step, s.connections));
    }
    store::write_atomic(path, text.as_bytes())
}

/// Reads `connections.csv` back (for Fig. 5).
pub fn read_connections(path: &Path) -> Result<Vec<ConnectionSample>, String> {
    let mut rdr = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    rdr.deserialize()
        .map(|r| r.map_err(|e| format!("{}: {e}", path.display())))
        .collect()
}

/// Every point result in a results folder, sorted by id.
pub fn load_points(store: &Store, grid: &Grid) -> Result<Vec<PointResult>, StoreError> {
    let mut out = Vec::new();
    for p in &grid.points {
        let path = store.point_dir(&p.id()).join("result.json");
        if path.is_file() {
            out.push(store::read_json(&path)?);
        }
    }
    Ok(out)
}

/// Every preparation record in a results folder.
pub fn load_pebbles(store: &Store) -> Result<Vec<PebbleRecord>, StoreError> {
    let dir = store.root.join("pebbles");
    let mut out: Vec<PebbleRecord> = Vec::new();
    for entry in store::io(&dir, std::fs::read_dir(&dir))? {
        let path = store::io(&dir, entry)?.path().join("info.json");
        if path.is_file() {
            out.push(store::read_json(&path)?);
        }
    }
    out.sort_by(|a, b| a.id.cmp(&b.id));
    Ok(out)
}

/// Every invocation record in `runs/` (unreadable ones are skipped: they only feed the cost
/// summary).
pub fn load_runs(store: &Store) -> Vec<RunRecord> {
    let Ok(dir) = std::fs::read_dir(store.runs_dir()) else {
        return Vec::new();
    };
    dir.filter_map(|e| e.ok())
        .filter_map(|e| store::read_json(&e.path()).ok())
        .collect()
}
