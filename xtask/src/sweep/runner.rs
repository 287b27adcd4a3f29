//! Runs the grid: prepares the pebbles, runs the collisions in parallel, and publishes every
//! unit atomically so a killed sweep resumes where it stopped.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use rayon::prelude::*;

use super::config::{ConfigSource, SweepConfig};
use super::cost::{self, CostEstimate};
use super::grid::{bcca_seed, Grid, PebbleKey, PebbleKind, Point, Shard};
use super::progress::Progress;
use super::records::{self, PebbleRecord, PointResult, RunRecord, POINT_SCHEMA, SERIES_FILE};
use super::report::{self, ReportSummary};
use super::stages::{PebbleInfo, StageError, Stages};
use super::store::{self, Staging, Store, StoreError};

/// Sweep failures (each prints as one clear sentence).
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// Bad config.
    #[error(transparent)]
    Config(#[from] super::config::ConfigError),
    /// Results folder problem.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A pipeline stage failed while preparing a pebble.
    #[error("preparing pebble {id}: {source}")]
    Prepare {
        /// Unit id.
        id: String,
        /// Why.
        source: StageError,
    },
    /// Some collisions failed (the others are saved; rerun to retry the failed ones).
    #[error("{failed} of {total} points failed (finished points are saved; rerun to retry); first: {first}")]
    Points {
        /// Failed count.
        failed: usize,
        /// Attempted count.
        total: usize,
        /// First error.
        first: String,
    },
    /// Report stage failed.
    #[error("report: {0}")]
    Report(String),
    /// The estimated cost needs confirmation.
    #[error(
        "{0}\nrerun with --yes to start it (or use --shard / --emit-slurm to run it on a cluster)"
    )]
    NeedsYes(String),
    /// `--merge` before every shard finished.
    #[error("cannot merge {dir}: {missing} of {total} points have no result yet (first missing: {first}); run the missing shards first")]
    Incomplete {
        /// Results folder.
        dir: PathBuf,
        /// Missing count.
        missing: usize,
        /// Grid size.
        total: usize,
        /// A missing point id.
        first: String,
    },
    /// Thread pool setup.
    #[error("--threads: {0}")]
    Threads(String),
    /// Log file.
    #[error("cannot open the sweep log: {0}")]
    Log(std::io::Error),
}

/// How a sweep is run (command-line options; none of them changes the numbers).
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Results folder.
    pub out: PathBuf,
    /// The slice of the grid to run.
    pub shard: Shard,
    /// Move an incompatible results folder aside and start fresh.
    pub force: bool,
    /// Confirm an expensive sweep.
    pub yes: bool,
    /// Worker threads (`None`: rayon's default, one per core).
    pub threads: Option<usize>,
    /// No stderr output (the log file is still written).
    pub quiet: bool,
    /// Only prepare pebbles (the first Slurm stage).
    pub prepare_only: bool,
}

/// How a sweep invocation ended.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// All done already; nothing was run.
    NothingToDo {
        /// Grid points.
        points: usize,
    },
    /// A shard finished; `--merge` makes the report.
    ShardDone {
        /// Points run now.
        ran: usize,
    },
    /// Pebbles prepared (`--prepare-only`).
    Prepared {
        /// Units prepared.
        units: usize,
    },
    /// The report was (re)built.
    Report(ReportSummary),
}

fn unix_now() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
}

/// Runs `f` on a pool of `threads` workers (or rayon's default pool).
pub fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, SweepError> {
    match threads {
        None => Ok(f()),
        Some(0) => Err(SweepError::Threads("must be >= 1".into())),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(f))
            .map_err(|e| SweepError::Threads(e.to_string())),
    }
}

/// The sweep: `cargo xtask sweep`.
pub fn run_sweep(
    src: &ConfigSource,
    cfg: &SweepConfig,
    opts: &RunOptions,
    stages: &dyn Stages,
) -> Result<Outcome, SweepError> {
    let threads = opts.threads;
    with_threads(threads, || Runner::new(src, cfg, opts, stages)?.run())?
}

/// `cargo xtask sweep --merge`: the report from a folder that shards filled.
pub fn run_merge(
    out: &Path,
    quiet: bool,
    threads: Option<usize>,
    stages: &dyn Stages,
) -> Result<Outcome, SweepError> {
    let (store, _manifest) = Store::open_existing(out)?;
    let src = ConfigSource::locate(&store.config_path().display().to_string())?;
    let cfg = src.parse()?;
    let progress = Progress::new(Some(&store.log_path()), quiet).map_err(SweepError::Log)?;
    let grid = Grid::new(&cfg);
    let missing: Vec<&Point> = grid
        .points
        .iter()
        .filter(|p| !point_done(&store, p))
        .collect();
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

fn point_done(store: &Store, p: &Point) -> bool {
    store.point_dir(&p.id()).join("result.json").is_file()
}

struct Runner<'a> {
    cfg: &'a SweepConfig,
    opts: &'a RunOptions,
    stages: &'a dyn Stages,
    store: Store,
    grid: Grid,
    progress: Progress,
    tag: String,
}

/// The preparation chain of one material.
#[derive(Debug, Default)]
struct MaterialNeeds {
    /// phi_s -> the pebble kinds needed there.
    at: BTreeMap<OrdF64, Vec<PebbleKind>>,
}

/// An f64 key with a total order (phi_s values are finite; validated by the config).
#[derive(Debug, Clone, Copy, PartialEq)]
struct OrdF64(f64);
impl Eq for OrdF64 {}
impl PartialOrd for OrdF64 {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for OrdF64 {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

impl<'a> Runner<'a> {
    fn new(
        src: &ConfigSource,
        cfg: &'a SweepConfig,
        opts: &'a RunOptions,
        stages: &'a dyn Stages,
    ) -> Result<Self, SweepError> {
        let store = Store::open(&opts.out, &cfg.numbers_hash(), &cfg.name, opts.force)?;
        store::write_atomic(&store.config_path(), src.text.as_bytes())?;
        let progress =
            Progress::new(Some(&store.log_path()), opts.quiet).map_err(SweepError::Log)?;
        Ok(Self {
            cfg,
            opts,
            stages,
            grid: Grid::new(cfg),
            store,
            progress,
            tag: opts.shard.tag(),
        })
    }

    fn run(mut self) -> Result<Outcome, SweepError> {
        let started = Instant::now();
        let started_unix = unix_now();
        let stale = self.store.clean_stale(&self.tag)?;
        let mine: Vec<&Point> = self.grid.shard_points(self.opts.shard);
        let pending: Vec<Point> = mine
            .iter()
            .filter(|p| !point_done(&self.store, p))
            .map(|p| (*p).clone())
            .collect();
        let needs = if self.opts.prepare_only {
            // The preparation stage is sharded by material (each material's compression is
            // one sequential chain), not by point.
            let shard = self.opts.shard;
            let mut all = self.needs(&self.grid.points);
            all.retain(|mi, _| shard.owns(*mi));
            all
        } else {
            self.needs(&pending)
        };
        let units_pending = self.pending_units(&needs);
        let whole = self.opts.shard.n == 1;

        self.progress.line(&format!(
            "sweep '{}' (config {}) in {}: shard {} has {} of {} points, {} to run; {} pebble \
             units to prepare{}",
            self.cfg.name,
            self.cfg.numbers_hash(),
            self.store.root.display(),
            self.opts.shard,
            mine.len(),
            self.grid.points.len(),
            if self.opts.prepare_only {
                0
            } else {
                pending.len()
            },
            units_pending,
            if stale > 0 {
                format!("; removed {stale} unfinished unit(s) of a killed run")
            } else {
                String::new()
            }
        ));

        if units_pending == 0 && (pending.is_empty() || self.opts.prepare_only) {
            if self.opts.prepare_only {
                self.progress
                    .line("all pebbles already prepared: nothing to do");
                return Ok(Outcome::NothingToDo { points: mine.len() });
            }
            if !whole {
                self.progress.line(&format!(
                    "shard {} is complete: nothing to do (run --merge once every shard is)",
                    self.opts.shard
                ));
                return Ok(Outcome::NothingToDo { points: mine.len() });
            }
            if report::is_current(&self.store, self.grid.points.len()) {
                self.progress.line(&format!(
                    "sweep '{}' is complete ({} points): nothing to do. Report: {}",
                    self.cfg.name,
                    self.grid.points.len(),
                    self.store.report_dir().join("index.md").display()
                ));
                return Ok(Outcome::NothingToDo {
                    points: self.grid.points.len(),
                });
            }
        }

        let compress_to: Vec<(usize, f64)> = needs
            .iter()
            .filter_map(|(&mi, need)| {
                let phis = self.cell_phis(mi, need);
                phis.iter()
                    .any(|p| !self.unit_done(&self.cell_id(mi, *p)))
                    .then(|| (mi, phis.last().copied().unwrap_or(0.0)))
            })
            .collect();
        let estimate = cost::estimate(
            self.cfg,
            &compress_to,
            if self.opts.prepare_only {
                &[]
            } else {
                &pending
            },
        );
        self.confirm_cost(&estimate)?;

        let total_units = units_pending
            + if self.opts.prepare_only {
                0
            } else {
                pending.len()
            };
        self.progress.start_bar(total_units as u64, &self.cfg.name);

        let mut monomer_steps = 0.0;
        let (prepared, mut prep_errors) = self.prepare(&needs, &mut monomer_steps);
        if self.opts.prepare_only {
            self.progress.finish_bar();
            self.record_run(started_unix, started, prepared, 0, monomer_steps)?;
            if !prep_errors.is_empty() {
                return Err(prep_errors.remove(0));
            }
            self.progress.line(&format!(
                "prepared {prepared} pebble unit(s); --prepare-only: stopping"
            ));
            return Ok(Outcome::Prepared { units: prepared });
        }

        let results: Vec<Result<PointResult, String>> = pending
            .par_iter()
            .map(|p| {
                let pebble = self.store.pebble_dir(&p.pebble.id());
                let r = if self.unit_done(&p.pebble.id()) {
                    self.run_point(p)
                } else {
                    Err(format!(
                        "pebble {} was not prepared (see the preparation error)",
                        pebble.display()
                    ))
                };
                match &r {
                    Ok(res) => self.progress.line(&format!(
                        "point {}: {} a/r_p = {:.4} N_con = {} ({} steps, {:.1} s)",
                        res.id,
                        res.measure.outcome,
                        res.measure.a_over_rp,
                        res.measure.n_con,
                        res.measure.steps,
                        res.wall_s
                    )),
                    Err(e) => self.progress.line(&format!("point {} FAILED: {e}", p.id())),
                }
                self.progress.inc();
                r
            })
            .collect();
        self.progress.finish_bar();

        let ok: Vec<&PointResult> = results.iter().filter_map(|r| r.as_ref().ok()).collect();
        monomer_steps += ok.iter().map(|r| r.monomer_steps).sum::<f64>();
        self.record_run(started_unix, started, prepared, ok.len(), monomer_steps)?;
        let failed: Vec<&String> = results.iter().filter_map(|r| r.as_ref().err()).collect();
        if !prep_errors.is_empty() {
            // The other materials' points are saved; the report waits for a complete grid.
            self.progress.line(&format!(
                "{} of {} points ran; a pebble preparation failed, so the report is not built",
                ok.len(),
                results.len()
            ));
            return Err(prep_errors.remove(0));
        }
        if let Some(first) = failed.first() {
            return Err(SweepError::Points {
                failed: failed.len(),
                total: results.len(),
                first: (*first).clone(),
            });
        }
        self.progress.line(&format!(
            "ran {} point(s) and {} pebble unit(s) in {:.1} s ({:.3e} monomer-steps)",
            ok.len(),
            prepared,
            started.elapsed().as_secs_f64(),
            monomer_steps
        ));
        if !whole {
            self.progress.line(&format!(
                "shard {} done; when every shard is, run: cargo xtask sweep --merge --out {}",
                self.opts.shard,
                self.store.root.display()
            ));
            return Ok(Outcome::ShardDone { ran: ok.len() });
        }
        let summary = report::build(
            &self.store,
            self.cfg,
            &self.grid,
            self.stages,
            &self.progress,
        )
        .map_err(SweepError::Report)?;
        Ok(Outcome::Report(summary))
    }

    fn confirm_cost(&self, est: &CostEstimate) -> Result<(), SweepError> {
        // Only measure the engine when the work is large enough for the answer to matter: the
        // measurement itself takes a few seconds.
        let big = est.total_monomer_steps() > cost::CONFIRM_MONOMER_STEPS;
        let msps = if big {
            self.cfg
                .materials
                .first()
                .and_then(|m| self.stages.engine_msps(&m.material).ok())
        } else {
            None
        };
        let text = est.describe(msps);
        self.progress.line(&text);
        if big && !self.opts.yes {
            return Err(SweepError::NeedsYes(text));
        }
        Ok(())
    }

    fn record_run(
        &self,
        started_unix: u64,
        started: Instant,
        units: usize,
        points: usize,
        monomer_steps: f64,
    ) -> Result<(), SweepError> {
        let rec = RunRecord {
            shard: self.tag.clone(),
            started_unix,
            wall_s: started.elapsed().as_secs_f64(),
            units_prepared: units,
            points_run: points,
            monomer_steps,
            threads: rayon::current_num_threads(),
        };
        let path = self.store.runs_dir().join(format!(
            "{}-{}-{}.json",
            self.tag,
            started_unix,
            std::process::id()
        ));
        store::write_json(&path, &rec)?;
        Ok(())
    }

    /// Which pebbles the given points need, per material.
    fn needs(&self, points: &[impl std::borrow::Borrow<Point>]) -> BTreeMap<usize, MaterialNeeds> {
        let mut needs: BTreeMap<usize, MaterialNeeds> = BTreeMap::new();
        for p in points {
            let key = &p.borrow().pebble;
            let kinds = needs
                .entry(key.material_index)
                .or_default()
                .at
                .entry(OrdF64(key.phi_s))
                .or_default();
            if !kinds.contains(&key.kind) {
                kinds.push(key.kind);
            }
        }
        needs
    }

    fn bcca_id(&self, mi: usize) -> String {
        format!(
            "{}_bcca{}",
            self.cfg.materials[mi].material.name, self.cfg.pebbles.cell_monomers
        )
    }

    fn cell_id(&self, mi: usize, phi_s: f64) -> String {
        format!(
            "{}_cell{}_phi{}",
            self.cfg.materials[mi].material.name, self.cfg.pebbles.cell_monomers, phi_s
        )
    }

    /// The phi_s values whose cells must exist for the needed pebbles: with chained
    /// compression every grid phi_s up to the largest needed one.
    fn cell_phis(&self, mi: usize, needs: &MaterialNeeds) -> Vec<f64> {
        let Some(max) = needs.at.keys().next_back().map(|k| k.0) else {
            return Vec::new();
        };
        if self.cfg.pebbles.chain_compression {
            self.cfg.materials[mi]
                .phi_s
                .iter()
                .copied()
                .filter(|p| *p <= max)
                .collect()
        } else {
            needs.at.keys().map(|k| k.0).collect()
        }
    }

    fn unit_done(&self, id: &str) -> bool {
        self.store.pebble_dir(id).join("info.json").is_file()
    }

    fn pending_units(&self, needs: &BTreeMap<usize, MaterialNeeds>) -> usize {
        let mut n = 0;
        for (&mi, need) in needs {
            let mut any_cell_pending = false;
            for phi in self.cell_phis(mi, need) {
                if !self.unit_done(&self.cell_id(mi, phi)) {
                    n += 1;
                    any_cell_pending = true;
                }
            }
            if any_cell_pending && !self.unit_done(&self.bcca_id(mi)) {
                n += 1;
            }
            for (phi, kinds) in &need.at {
                for &kind in kinds {
                    if !self.unit_done(&self.pebble_key(mi, phi.0, kind).id()) {
                        n += 1;
                    }
                }
            }
        }
        n
    }

    fn pebble_key(&self, mi: usize, phi_s: f64, kind: PebbleKind) -> PebbleKey {
        PebbleKey {
            material_index: mi,
            material: self.cfg.materials[mi].material.name.clone(),
            phi_s,
            kind,
        }
    }

    /// Prepares every needed pebble; materials in parallel, each material's chain in order.
    /// A material whose preparation fails does not stop the others: their points still run,
    /// and the failures are returned.
    fn prepare(
        &self,
        needs: &BTreeMap<usize, MaterialNeeds>,
        monomer_steps: &mut f64,
    ) -> (usize, Vec<SweepError>) {
        let per_material: Vec<(usize, f64, Option<SweepError>)> = needs
            .par_iter()
            .map(|(&mi, need)| {
                let (mut units, mut ms) = (0, 0.0);
                let err = self.prepare_chain(mi, need, &mut units, &mut ms).err();
                (units, ms, err)
            })
            .collect();
        let mut units = 0;
        let mut errors = Vec::new();
        for (u, ms, err) in per_material {
            units += u;
            *monomer_steps += ms;
            if let Some(e) = err {
                self.progress.line(&format!("error: {e}"));
                errors.push(e);
            }
        }
        (units, errors)
    }

    /// One material's chain: BCCA, then each cell in phi_s order, carving where needed.
    fn prepare_chain(
        &self,
        mi: usize,
        need: &MaterialNeeds,
        units: &mut usize,
        ms: &mut f64,
    ) -> Result<(), SweepError> {
        let m = &self.cfg.materials[mi].material;
        let pebbles = self.cfg.materials[mi].pebble_config(&self.cfg.pebbles);
        let phis = self.cell_phis(mi, need);
        let cells_pending = phis.iter().any(|p| !self.unit_done(&self.cell_id(mi, *p)));
        let bcca_id = self.bcca_id(mi);
        if cells_pending && !self.unit_done(&bcca_id) {
            let seed = bcca_seed(self.cfg.master_seed, m, self.cfg.pebbles.cell_monomers);
            let info = self.unit(&bcca_id, "bcca", Some(seed), |dir| {
                self.stages
                    .bcca(m, self.cfg.pebbles.cell_monomers, seed, dir)
            })?;
            *units += 1;
            *ms += info.monomer_steps;
        }
        let bcca_file = self.store.pebble_dir(&bcca_id).join("aggregate.json");
        let mut prev = bcca_file.clone();
        for phi in phis {
            let cell_id = self.cell_id(mi, phi);
            if !self.unit_done(&cell_id) {
                let input = if pebbles.chain_compression {
                    prev.clone()
                } else {
                    bcca_file.clone()
                };
                let info = self.unit(&cell_id, "compress", None, |dir| {
                    self.stages.compress(&input, phi, &pebbles, dir)
                })?;
                *units += 1;
                *ms += info.monomer_steps;
            }
            let cell_file = self.store.pebble_dir(&cell_id).join("aggregate.json");
            if let Some(kinds) = need.at.get(&OrdF64(phi)) {
                for &kind in kinds {
                    let id = self.pebble_key(mi, phi, kind).id();
                    if !self.unit_done(&id) {
                        let info = self.unit(&id, "carve", None, |dir| {
                            self.stages.carve(&cell_file, kind, &pebbles, dir)
                        })?;
                        *units += 1;
                        *ms += info.monomer_steps;
                    }
                }
            }
            prev = cell_file;
        }
        Ok(())
    }

    /// Computes one preparation unit in a temp folder and publishes it.
    fn unit(
        &self,
        id: &str,
        stage: &str,
        seed: Option<u64>,
        f: impl FnOnce(&Path) -> Result<PebbleInfo, StageError>,
    ) -> Result<PebbleInfo, SweepError> {
        self.progress.line(&format!("{stage} {id} ..."));
        let staging = Staging::begin(&self.store.pebble_dir(id), &self.tag)?;
        let t = Instant::now();
        let mut info = f(&staging.tmp).map_err(|source| SweepError::Prepare {
            id: id.to_string(),
            source,
        })?;
        if info.wall_s == 0.0 {
            info.wall_s = t.elapsed().as_secs_f64();
        }
        let rec = PebbleRecord {
            id: id.to_string(),
            stage: stage.to_string(),
            seed,
            info: info.clone(),
        };
        // info.json last: its presence marks the unit complete even if a file system without
        // atomic directory renames is in use.
        store::write_json(&staging.tmp.join("info.json"), &rec)?;
        staging.commit()?;
        self.progress.line(&format!(
            "{stage} {id}: {} monomers, {} contacts{} in {:.1} s",
            info.monomers,
            info.contacts,
            info.filling_factor
                .map(|f| format!(", phi = {f:.4}"))
                .unwrap_or_default(),
            info.wall_s
        ));
        self.progress.inc();
        Ok(info)
    }

    fn run_point(&self, p: &Point) -> Result<PointResult, String> {
        let id = p.id();
        let pebble = self.store.pebble_dir(&p.pebble.id()).join("aggregate.json");
        let staging =
            Staging::begin(&self.store.point_dir(&id), &self.tag).map_err(|e| e.to_string())?;
        let out = self
            .stages
            .collide(
                &pebble,
                p.v0_cm_s,
                p.seed,
                &self.cfg.collision,
                &staging.tmp,
            )
            .map_err(|e| e.to_string())?;
        records::write_connections(&staging.tmp.join(SERIES_FILE), &out.connections)
            .map_err(|e| e.to_string())?;
        let res = PointResult {
            schema_version: POINT_SCHEMA,
            id: id.clone(),
            material: p.pebble.material.clone(),
            phi_s: p.pebble.phi_s,
            pebble_kind: p.pebble.kind,
            pebble_id: p.pebble.id(),
            v0_cm_s: p.v0_cm_s,
            orientation: p.orientation,
            seed: p.seed,
            monomer_steps: out.measure.monomers as f64 * out.measure.steps as f64,
            measure: out.measure,
            wall_s: out.wall_s,
            code_version: out.code_version,
        };
        store::write_json(&staging.tmp.join("result.json"), &res).map_err(|e| e.to_string())?;
        staging.commit().map_err(|e| e.to_string())?;
        Ok(res)
    }
}
#[cfg(test)]
mod tests {
    //! The runner's bookkeeping (resume, shards, merge, refusal) against a test double of the
    //! stages; the real pipeline is exercised by `tests/tests/sweep_smoke.rs`.
    use super::super::config::{CollisionConfig, PebbleConfig};
    use super::super::records::load_points;
    use super::super::stages::{
        CollisionMeasure, CollisionOutput, ConnectionSample, FitDatum, FitKind, FitOutcome,
        ModelPoint,
    };
    use super::*;
    use jkr_contact::Material;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[derive(Default)]
    struct Fake {
        collisions: AtomicUsize,
        compressions: AtomicUsize,
    }

    fn info() -> PebbleInfo {
        PebbleInfo {
            monomers: 10,
            contacts: 9,
            filling_factor: None,
            characteristic_radius_cm: None,
            wall_s: 0.0,
            monomer_steps: 100.0,
        }
    }

    impl Stages for Fake {
        fn bcca(
            &self,
            _: &Material,
            _: usize,
            seed: u64,
            out: &Path,
        ) -> Result<PebbleInfo, StageError> {
            std::fs::write(out.join("aggregate.json"), seed.to_string()).unwrap();
            Ok(info())
        }
        fn compress(
            &self,
            input: &Path,
            phi: f64,
            _: &PebbleConfig,
            out: &Path,
        ) -> Result<PebbleInfo, StageError> {
            self.compressions.fetch_add(1, Ordering::SeqCst);
            let prev = std::fs::read_to_string(input).unwrap();
            std::fs::write(out.join("aggregate.json"), format!("{prev}/{phi}")).unwrap();
            Ok(info())
        }
        fn carve(
            &self,
            input: &Path,
            kind: PebbleKind,
            _: &PebbleConfig,
            out: &Path,
        ) -> Result<PebbleInfo, StageError> {
            let prev = std::fs::read_to_string(input).unwrap();
            std::fs::write(out.join("aggregate.json"), format!("{prev}/{}", kind.tag())).unwrap();
            Ok(info())
        }
        fn collide(
            &self,
            pebble: &Path,
            v0: f64,
            seed: u64,
            _: &CollisionConfig,
            _: &Path,
        ) -> Result<CollisionOutput, StageError> {
            self.collisions.fetch_add(1, Ordering::SeqCst);
            let p = std::fs::read_to_string(pebble).unwrap();
            let x = (seed % 1000) as f64 / 1e4 + v0.log10() / 10.0 + p.len() as f64 / 1e3;
            Ok(CollisionOutput {
                measure: CollisionMeasure {
                    outcome: "stick".into(),
                    a_cm: x * 1e-4,
                    r_p_cm: 1e-4,
                    a_over_rp: x,
                    a_over_rp_err: 0.01,
                    n_con: 10,
                    n_con_norm: 0.1,
                    monomers: 20,
                    steps: 50,
                    momentum_error: 0.0,
                    energy_error: 0.0,
                },
                connections: vec![
                    ConnectionSample {
                        step: 0,
                        connections: 9,
                    },
                    ConnectionSample {
                        step: 10,
                        connections: 12,
                    },
                ],
                wall_s: 0.01,
                code_version: "fake".into(),
            })
        }
        fn fit(
            &self,
            _: FitKind,
            d: &[FitDatum],
            _: &[Material],
            _: [f64; 2],
            _: f64,
        ) -> Result<FitOutcome, StageError> {
            Ok(FitOutcome {
                best: 1.0 + d.len() as f64,
                sigma2_min: 0.5,
                curve: vec![[1.0, 1.0], [2.0, 0.5], [3.0, 1.0]],
            })
        }
        fn plot_sigma2(&self, _: FitKind, _: &FitOutcome, path: &Path) -> Result<(), StageError> {
            std::fs::write(path, "<svg/>").unwrap();
            Ok(())
        }
        fn model_curve(
            &self,
            _: &Material,
            _: f64,
            _: f64,
            _: f64,
            v0: &[f64],
        ) -> Result<Vec<ModelPoint>, StageError> {
            Ok(v0
                .iter()
                .map(|v| ModelPoint {
                    v0_cm_s: *v,
                    a_over_rp: v.sqrt() / 100.0,
                    n_con_norm: 0.1,
                })
                .collect())
        }
        fn comet_summary(&self, _: &Path) -> Result<serde_json::Value, StageError> {
            Ok(serde_json::json!({"p_c_pa": 100.0}))
        }
        fn engine_msps(&self, _: &Material) -> Result<f64, StageError> {
            Ok(1e6)
        }
    }

    fn setup() -> (ConfigSource, SweepConfig) {
        let mut src = ConfigSource::locate("quick").unwrap();
        src.origin = "test".into();
        let cfg = src.parse().unwrap();
        (src, cfg)
    }

    fn opts(out: &Path, shard: Shard) -> RunOptions {
        RunOptions {
            out: out.to_path_buf(),
            shard,
            force: false,
            yes: false,
            threads: Some(2),
            quiet: true,
            prepare_only: false,
        }
    }

    fn measures(store: &Store, grid: &Grid) -> Vec<(String, CollisionMeasure)> {
        load_points(store, grid)
            .unwrap()
            .into_iter()
            .map(|p| (p.id, p.measure))
            .collect()
    }

    #[test]
    fn resume_rerun_and_shard_merge() {
        let (src, cfg) = setup();
        let grid = Grid::new(&cfg);
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a");
        let fake = Fake::default();
        let o = run_sweep(&src, &cfg, &opts(&a, Shard::ALL), &fake).unwrap();
        assert!(matches!(o, Outcome::Report(_)));
        assert_eq!(fake.collisions.load(Ordering::SeqCst), grid.points.len());
        assert!(a.join("report/index.md").is_file());
        assert!(a.join("report/fig4_v0_a_over_rp.svg").is_file());
        assert!(a.join("results/fit-data.csv").is_file());

        // A finished sweep rerun does nothing.
        let o = run_sweep(&src, &cfg, &opts(&a, Shard::ALL), &fake).unwrap();
        assert!(matches!(o, Outcome::NothingToDo { .. }));
        assert_eq!(fake.collisions.load(Ordering::SeqCst), grid.points.len());

        // A "killed" point (its folder gone, a temp folder left behind) is rerun, alone.
        let victim = grid.points[1].id();
        std::fs::remove_dir_all(a.join("points").join(&victim)).unwrap();
        std::fs::create_dir_all(a.join("points").join(format!("{victim}.tmp-all"))).unwrap();
        run_sweep(&src, &cfg, &opts(&a, Shard::ALL), &fake).unwrap();
        assert_eq!(
            fake.collisions.load(Ordering::SeqCst),
            grid.points.len() + 1
        );
        assert!(!a.join("points").join(format!("{victim}.tmp-all")).exists());

        // Two shards into one folder, merged, equal the unsharded run.
        let b = dir.path().join("b");
        for k in 1..=2 {
            let o = run_sweep(&src, &cfg, &opts(&b, Shard { k, n: 2 }), &fake).unwrap();
            assert!(matches!(o, Outcome::ShardDone { .. }));
        }
        assert!(!b.join("report/index.md").exists());
        run_merge(&b, true, None, &fake).unwrap();
        let (sa, sb) = (Store { root: a.clone() }, Store { root: b.clone() });
        assert_eq!(measures(&sa, &grid), measures(&sb, &grid));
        let fa = std::fs::read_to_string(a.join("results/fit-data.csv")).unwrap();
        let fb = std::fs::read_to_string(b.join("results/fit-data.csv")).unwrap();
        assert_eq!(fa, fb);
    }

    #[test]
    fn merge_before_all_shards_is_refused() {
        let (src, cfg) = setup();
        let dir = tempfile::tempdir().unwrap();
        let fake = Fake::default();
        run_sweep(&src, &cfg, &opts(dir.path(), Shard { k: 1, n: 3 }), &fake).unwrap();
        let e = run_merge(dir.path(), true, None, &fake).unwrap_err();
        assert!(e.to_string().contains("have no result yet"), "{e}");
    }

    #[test]
    fn chained_compression_runs_each_phi_once() {
        let (src, cfg) = setup();
        let dir = tempfile::tempdir().unwrap();
        let fake = Fake::default();
        run_sweep(&src, &cfg, &opts(dir.path(), Shard::ALL), &fake).unwrap();
        let cells: usize = cfg.materials.iter().map(|m| m.phi_s.len()).sum();
        assert_eq!(fake.compressions.load(Ordering::SeqCst), cells);
        // ice phi 0.3 was compressed from the previous cell of the chain, and so on back to the
        // BCCA (the fake writes each input's text followed by the new phi).
        let agg = std::fs::read_to_string(dir.path().join(format!(
            "pebbles/ice_cell{}_phi0.3/aggregate.json",
            cfg.pebbles.cell_monomers
        )))
        .unwrap();
        let chain: String = cfg.materials[0]
            .phi_s
            .iter()
            .map(|p| format!("/{p}"))
            .collect();
        assert!(agg.ends_with(&chain), "{agg} vs {chain}");
    }

    #[test]
    fn other_config_in_folder_is_refused() {
        let (src, cfg) = setup();
        let dir = tempfile::tempdir().unwrap();
        let fake = Fake::default();
        run_sweep(&src, &cfg, &opts(dir.path(), Shard { k: 1, n: 50 }), &fake).unwrap();
        let mut other = cfg.clone();
        other.master_seed += 1;
        let e = run_sweep(
            &src,
            &other,
            &opts(dir.path(), Shard { k: 1, n: 50 }),
            &fake,
        )
        .unwrap_err();
        assert!(e.to_string().contains("different configuration"), "{e}");
    }
}
