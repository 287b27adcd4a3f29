//! The sweep's stored records: what a point's `result.json`, a prepared unit's `info.json`
//! and an invocation's `runs/*.json` hold, the connection series file, and their loaders.
//! The runner writes them; the report reads them back (`docs/sweep.md`, "Output layout").

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::grid::{Grid, PebbleKind, Point};
use super::integrity;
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
    /// Which independent BCCA cell the pebble came from (`pebbles.realizations`); not written
    /// at 0, so a sweep without realizations writes the same `result.json` as before.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub realization: u32,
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

fn is_zero(r: &u32) -> bool {
    *r == 0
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

/// What the results folder holds for one unit.
#[derive(Debug, Clone, PartialEq)]
pub enum Stored<T> {
    /// No published folder.
    Missing,
    /// A published folder whose files do not verify (why); it must be redone.
    Invalid(String),
    /// A verified record.
    Valid(T),
}

/// Verifies a published unit folder and reads its record file, which must name `id`.
fn check<T: serde::de::DeserializeOwned>(
    dir: &Path,
    required: &[&str],
    record: &str,
    id: &str,
    id_of: impl Fn(&T) -> &str,
) -> Stored<T> {
    if !dir.exists() {
        return Stored::Missing;
    }
    if let Err(why) = integrity::verify(dir, required) {
        return Stored::Invalid(why);
    }
    match store::read_json::<T>(&dir.join(record)) {
        Ok(r) if id_of(&r) == id => Stored::Valid(r),
        Ok(r) => Stored::Invalid(format!("{record} is the record of {}", id_of(&r))),
        Err(e) => Stored::Invalid(e.to_string()),
    }
}

/// The stored result of point `p`: its folder verified against its checksums.
pub fn check_point(store: &Store, p: &Point) -> Stored<PointResult> {
    let id = p.id();
    check(
        &store.point_dir(&id),
        &["result.json", SERIES_FILE],
        "result.json",
        &id,
        |r: &PointResult| &r.id,
    )
}

/// The stored preparation unit `id`: its folder verified against its checksums.
pub fn check_unit(store: &Store, id: &str) -> Stored<PebbleRecord> {
    check(
        &store.pebble_dir(id),
        &["info.json", "aggregate.json"],
        "info.json",
        id,
        |r: &PebbleRecord| &r.id,
    )
}

/// Every point result of the grid, sorted by id: all of them or an error naming the first
/// point that is missing or does not verify (a report is never built from part of a grid).
pub fn load_points(store: &Store, grid: &Grid) -> Result<Vec<PointResult>, StoreError> {
    let mut out = Vec::new();
    for p in &grid.points {
        match check_point(store, p) {
            Stored::Valid(r) => out.push(r),
            Stored::Missing => return Err(StoreError::Missing { id: p.id() }),
            Stored::Invalid(reason) => return Err(StoreError::Unverified { id: p.id(), reason }),
        }
    }
    Ok(out)
}

/// Whether a folder name is a unit in flight or set aside (`<id>.tmp-<tag>`, `<id>.bad-<tag>`).
pub fn is_scratch(name: &str) -> bool {
    name.contains(".tmp-") || name.contains(".bad-")
}

/// Every published preparation record, verified; a unit that does not verify is an error.
pub fn load_pebbles(store: &Store) -> Result<Vec<PebbleRecord>, StoreError> {
    let dir = store.root.join("pebbles");
    let mut out: Vec<PebbleRecord> = Vec::new();
    for entry in store::io(&dir, std::fs::read_dir(&dir))? {
        let entry = store::io(&dir, entry)?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if is_scratch(&name) || !entry.path().is_dir() {
            continue;
        }
        match check_unit(store, &name) {
            Stored::Valid(r) => out.push(r),
            Stored::Missing => {}
            Stored::Invalid(reason) => return Err(StoreError::Unverified { id: name, reason }),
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
