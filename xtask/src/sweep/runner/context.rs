//! The state one sweep invocation shares between its stages, and the ids and completion
//! markers of its units (`docs/sweep.md`, "Output layout").

use super::super::config::{ConfigSource, SweepConfig};
use super::super::grid::{realization_suffix, Grid, PebbleKey, PebbleKind};
use super::super::lock::Lock;
use super::super::progress::Progress;
use super::super::records::{check_unit, Stored};
use super::super::stages::Stages;
use super::super::store::{self, Store};
use super::options::{RunOptions, SweepError};

/// One invocation: its config, options, results folder, grid and progress output.
pub(super) struct Runner<'a> {
    pub(super) cfg: &'a SweepConfig,
    pub(super) opts: &'a RunOptions,
    pub(super) stages: &'a dyn Stages,
    pub(super) store: Store,
    pub(super) grid: Grid,
    pub(super) progress: Progress,
    pub(super) tag: String,
    /// Held until the run ends (dropped with the runner, also on error).
    _lock: Lock,
}

impl<'a> Runner<'a> {
    /// Opens (or creates) the results folder, saves the config text beside it, opens the log.
    pub(super) fn new(
        src: &ConfigSource,
        cfg: &'a SweepConfig,
        opts: &'a RunOptions,
        stages: &'a dyn Stages,
    ) -> Result<Self, SweepError> {
        let tag = opts.shard.tag();
        let mut lock = Lock::acquire(&opts.out, &tag)?;
        let store = Store::open_locked(
            &opts.out,
            &cfg.numbers_hash(),
            &cfg.name,
            opts.force,
            &mut lock,
        )?;
        store::write_atomic(&store.config_path(), src.text.as_bytes())?;
        let progress =
            Progress::new(Some(&store.log_path()), opts.quiet).map_err(SweepError::Log)?;
        for note in &lock.taken_over {
            progress.line(note);
        }
        Ok(Self {
            cfg,
            opts,
            stages,
            grid: Grid::new(cfg),
            store,
            progress,
            tag,
            _lock: lock,
        })
    }

    /// Id of material `mi`'s BCCA cell of realization `r` (`_r<r>` appended for r >= 1).
    pub(super) fn bcca_id(&self, mi: usize, r: u32) -> String {
        format!(
            "{}_bcca{}{}",
            self.cfg.materials[mi].material.name,
            self.cfg.pebbles.cell_monomers,
            realization_suffix(r)
        )
    }

    /// Id of material `mi`'s cell of realization `r` compressed to `phi_s`.
    pub(super) fn cell_id(&self, mi: usize, phi_s: f64, r: u32) -> String {
        format!(
            "{}_cell{}_phi{}{}",
            self.cfg.materials[mi].material.name,
            self.cfg.pebbles.cell_monomers,
            phi_s,
            realization_suffix(r)
        )
    }

    /// Whether prepared unit `id` is published and verifies against its checksums.
    pub(super) fn unit_done(&self, id: &str) -> bool {
        matches!(check_unit(&self.store, id), Stored::Valid(_))
    }

    /// Key of material `mi`'s pebble of `kind` at `phi_s` from realization `r`.
    pub(super) fn pebble_key(&self, mi: usize, phi_s: f64, kind: PebbleKind, r: u32) -> PebbleKey {
        PebbleKey {
            material_index: mi,
            material: self.cfg.materials[mi].material.name.clone(),
            phi_s,
            kind,
            realization: r,
        }
    }
}
