//! The results folder: its layout, the manifest that ties it to one config, and atomic
//! publication of every result.
//!
//! ```text
//! OUT/
//!   manifest.json              config hash, code version (refuses a mismatched config)
//!   .lock-<shard>.json         the run holding the folder or shard (`lock`)
//!   sweep.toml                 the config that made it
//!   sweep.log                  every log line of every run (appended)
//!   pebbles/<pebble-id>/       aggregate.json, info.json (+ pressure.csv)
//!   points/<point-id>/         result.json, connections.csv, collision-sim's own files
//!   runs/<shard>-<unix>.json   wall time and monomer-steps of each invocation
//!   results/                   points.csv, points.json, fit-data.csv, fits.json
//!   report/                    index.md and the figures
//! ```
//!
//! A unit of work (a pebble or a point) is computed into `<id>.tmp-<tag>` and renamed into place
//! when complete. A folder without the `.tmp-` suffix is therefore always complete, a killed run
//! leaves only temp folders (removed on the next run of the same shard), and two shards writing
//! the same pebble on shared storage cannot tear it: the second rename fails and is ignored.
//! Every published folder is sealed with a `checksums.json` (`integrity`) before the rename.

use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use super::files::{io, read_json, write_atomic, write_json, StoreError};
use super::lock::Lock;

/// What `manifest.json` holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    /// Schema version of the folder layout.
    pub layout_version: u32,
    /// [`super::config::SweepConfig::numbers_hash`].
    pub config_hash: String,
    /// Config name.
    pub config_name: String,
    /// xtask version that created it.
    pub created_by: String,
}

/// Layout version written by this code.
pub const LAYOUT_VERSION: u32 = 1;

/// A results folder.
#[derive(Debug, Clone)]
pub struct Store {
    /// Its root.
    pub root: PathBuf,
}

impl Store {
    /// Opens (creating if needed) a folder for a config with hash `hash`. With `force`, a folder
    /// made by another config is renamed aside (never deleted) and a fresh one started.
    pub fn open(root: &Path, hash: &str, name: &str, force: bool) -> Result<Self, StoreError> {
        Self::open_with(root, hash, name, force, None)
    }

    /// [`Store::open`] for a run holding `lock` on `root`: `--force` moves the folder aside
    /// only while no other live run holds a lock there, and keeps `lock` in the fresh folder.
    pub fn open_locked(
        root: &Path,
        hash: &str,
        name: &str,
        force: bool,
        lock: &mut Lock,
    ) -> Result<Self, StoreError> {
        Self::open_with(root, hash, name, force, Some(lock))
    }

    fn open_with(
        root: &Path,
        hash: &str,
        name: &str,
        force: bool,
        mut lock: Option<&mut Lock>,
    ) -> Result<Self, StoreError> {
        let mut move_aside = |root: &Path| -> Result<(), StoreError> {
            if let Some(lock) = lock.as_deref_mut() {
                if let Some(h) = lock.others_alive(root)? {
                    return Err(StoreError::Locked {
                        dir: root.to_path_buf(),
                        holder: h.to_string(),
                        file: root.join(format!(".lock-{}.json", h.shard)),
                    });
                }
            }
            let aside = (1..)
                .map(|i| PathBuf::from(format!("{}.stale-{i}", root.display())))
                .find(|p| !p.exists())
                .unwrap_or_else(|| root.with_extension("stale"));
            io(root, fs::rename(root, &aside))?;
            if let Some(lock) = lock.as_deref_mut() {
                lock.move_from(&aside, root)?;
            }
            Ok(())
        };
        let store = Self {
            root: root.to_path_buf(),
        };
        let mpath = store.manifest_path();
        if mpath.is_file() {
            let m: Manifest = read_json(&mpath)?;
            if m.config_hash != hash {
                if !force {
                    return Err(StoreError::ConfigMismatch {
                        dir: root.to_path_buf(),
                        found: m.config_hash,
                        expected: hash.to_string(),
                    });
                }
                move_aside(root)?;
            }
        } else if root.is_dir() && has_visible_entries(root)? {
            // A non-empty folder that is not a sweep: do not scatter results into it.
            if !force {
                return Err(StoreError::NotEmpty(root.to_path_buf()));
            }
            move_aside(root)?;
        }
        // The manifest first: a second shard starting at the same moment on shared storage
        // then finds a sweep folder (or an empty one), never a half-made one.
        if !mpath.is_file() {
            write_json(
                &mpath,
                &Manifest {
                    layout_version: LAYOUT_VERSION,
                    config_hash: hash.to_string(),
                    config_name: name.to_string(),
                    created_by: format!("xtask {}", env!("CARGO_PKG_VERSION")),
                },
            )?;
        }
        for sub in ["pebbles", "points", "runs"] {
            let p = root.join(sub);
            io(&p, fs::create_dir_all(&p))?;
        }
        Ok(store)
    }

    /// Opens an existing folder for `--merge`, returning its manifest.
    pub fn open_existing(root: &Path) -> Result<(Self, Manifest), StoreError> {
        let store = Self {
            root: root.to_path_buf(),
        };
        let mpath = store.manifest_path();
        if !mpath.is_file() {
            return Err(StoreError::NotASweep(root.to_path_buf()));
        }
        let m = read_json(&mpath)?;
        Ok((store, m))
    }

    /// `manifest.json`.
    pub fn manifest_path(&self) -> PathBuf {
        self.root.join("manifest.json")
    }
    /// `sweep.log`.
    pub fn log_path(&self) -> PathBuf {
        self.root.join("sweep.log")
    }
    /// `sweep.toml`.
    pub fn config_path(&self) -> PathBuf {
        self.root.join("sweep.toml")
    }
    /// The finished folder of a pebble.
    pub fn pebble_dir(&self, id: &str) -> PathBuf {
        self.root.join("pebbles").join(id)
    }
    /// The finished folder of a point.
    pub fn point_dir(&self, id: &str) -> PathBuf {
        self.root.join("points").join(id)
    }
    /// The checkpoint folder of a point in flight (`checkpoints/<id>`): outside `points/`, never
    /// sealed or checked, removed when the point is published.
    pub fn checkpoint_dir(&self, id: &str) -> PathBuf {
        self.root.join("checkpoints").join(id)
    }
    /// `results/`.
    pub fn results_dir(&self) -> PathBuf {
        self.root.join("results")
    }
    /// `report/`.
    pub fn report_dir(&self) -> PathBuf {
        self.root.join("report")
    }
    /// `runs/`.
    pub fn runs_dir(&self) -> PathBuf {
        self.root.join("runs")
    }

    /// Removes temp folders left by a killed run of the same shard (`tag`). Other shards' temp
    /// folders are left alone: on shared storage they may be in flight right now.
    pub fn clean_stale(&self, tag: &str) -> Result<usize, StoreError> {
        let suffix = format!(".tmp-{tag}");
        let mut n = 0;
        for sub in ["pebbles", "points"] {
            let dir = self.root.join(sub);
            for entry in io(&dir, fs::read_dir(&dir))? {
                let path = io(&dir, entry)?.path();
                let name = path.file_name().and_then(|s| s.to_str()).unwrap_or("");
                if name.ends_with(&suffix) || name.ends_with(&format!(".bad-{tag}")) {
                    io(&path, fs::remove_dir_all(&path))?;
                    n += 1;
                }
            }
        }
        Ok(n)
    }
}

/// Whether `dir` holds anything but dot-files (the temp files of an atomic write in progress).
fn has_visible_entries(dir: &Path) -> Result<bool, StoreError> {
    for entry in io(dir, fs::read_dir(dir))? {
        let entry = io(dir, entry)?;
        if !entry.file_name().to_string_lossy().starts_with('.') {
            return Ok(true);
        }
    }
    Ok(false)
}

/// A unit of work being computed in a temp folder next to its final place.
#[derive(Debug)]
pub struct Staging {
    /// Temp folder to write into.
    pub tmp: PathBuf,
    /// Final folder.
    pub dest: PathBuf,
}

impl Staging {
    /// A fresh temp folder for `dest`, tagged with the shard so a rerun of the shard can clean it.
    pub fn begin(dest: &Path, tag: &str) -> Result<Self, StoreError> {
        let name = dest.file_name().and_then(|s| s.to_str()).unwrap_or("unit");
        let tmp = dest.with_file_name(format!("{name}.tmp-{tag}"));
        if dest.exists() {
            // Callers begin a unit only when its published folder is absent or does not
            // verify: set it aside by rename (atomic), then delete it.
            let bad = dest.with_file_name(format!("{name}.bad-{tag}"));
            if bad.exists() {
                io(&bad, fs::remove_dir_all(&bad))?;
            }
            if fs::rename(dest, &bad).is_ok() {
                io(&bad, fs::remove_dir_all(&bad))?;
            }
        }
        if tmp.exists() {
            io(&tmp, fs::remove_dir_all(&tmp))?;
        }
        io(&tmp, fs::create_dir_all(&tmp))?;
        Ok(Self {
            tmp,
            dest: dest.to_path_buf(),
        })
    }

    /// Seals the folder (`integrity::seal`, written last) and publishes it. If another process published the same unit first (shards on
    /// shared storage), keeps theirs: identical inputs and seeds give the same numbers.
    pub fn commit(self) -> Result<(), StoreError> {
        super::integrity::seal(&self.tmp)?;
        match fs::rename(&self.tmp, &self.dest) {
            Ok(()) => Ok(()),
            Err(_) if self.dest.is_dir() => {
                io(&self.tmp, fs::remove_dir_all(&self.tmp))?;
                Ok(())
            }
            Err(source) => Err(StoreError::Io {
                path: self.dest,
                source,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mismatched_config_is_refused_then_forced_aside() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("out");
        Store::open(&root, "aaaa", "x", false).unwrap();
        let e = Store::open(&root, "bbbb", "x", false).unwrap_err();
        assert!(e.to_string().contains("different configuration"), "{e}");
        Store::open(&root, "bbbb", "x", true).unwrap();
        assert!(dir
            .path()
            .join("out.stale-1")
            .join("manifest.json")
            .is_file());
        let m: Manifest = read_json(&root.join("manifest.json")).unwrap();
        assert_eq!(m.config_hash, "bbbb");
    }

    #[test]
    fn staging_publishes_whole_folders() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path(), "h", "x", false).unwrap();
        let dest = store.point_dir("p1");
        let s = Staging::begin(&dest, "all").unwrap();
        // A second shard computing the same unit at the same time.
        let other = Staging::begin(&dest, "1of2").unwrap();
        fs::write(s.tmp.join("result.json"), "{}").unwrap();
        assert!(!dest.exists());
        s.commit().unwrap();
        assert!(dest.join("result.json").is_file());
        super::super::integrity::verify(&dest, &["result.json"]).unwrap();
        // Its later publication keeps the first.
        other.commit().unwrap();
        assert!(dest.join("result.json").is_file());
        // A unit begun again (its folder did not verify) replaces the folder.
        let s = Staging::begin(&dest, "all").unwrap();
        assert!(!dest.exists());
        s.commit().unwrap();
        assert!(!dest.join("result.json").exists());
        // Stale temp folders of this shard are cleaned, others' kept.
        fs::create_dir_all(store.point_dir("p2.tmp-all")).unwrap();
        fs::create_dir_all(store.point_dir("p3.tmp-1of2")).unwrap();
        assert_eq!(store.clean_stale("all").unwrap(), 1);
        assert!(store.point_dir("p3.tmp-1of2").is_dir());
    }
}
