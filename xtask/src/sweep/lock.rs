//! One run per output folder and shard: a lock file `OUT/.lock-<tag>.json` created with
//! `create_new`, holding pid, host and start time, removed when the run ends (also on error).
//! A lock whose pid is not alive on this host is stale and taken over (`docs/sweep.md`,
//! "Resume, crash safety, determinism").

use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::files::{self as store, StoreError};

/// Tag of `--merge`'s lock (exclusive with every run, like an unsharded one).
pub const MERGE_TAG: &str = "merge";

/// What a lock file holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Holder {
    /// Shard tag (`all`, `KofN`) or `merge`.
    pub shard: String,
    /// Process id.
    pub pid: u32,
    /// Host name.
    pub host: String,
    /// Start (unix seconds).
    pub started_unix: u64,
}

impl Holder {
    /// This process as the holder of shard `tag`'s lock, now.
    pub fn this_process(tag: &str) -> Self {
        Self {
            shard: tag.to_string(),
            pid: std::process::id(),
            host: host_name(),
            started_unix: unix_now(),
        }
    }
}

impl std::fmt::Display for Holder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} run, pid {} on host {}, started at unix time {}",
            self.shard, self.pid, self.host, self.started_unix
        )
    }
}

/// A held lock; dropping it removes the file.
#[derive(Debug)]
pub struct Lock {
    /// The lock file.
    pub path: PathBuf,
    /// Stale locks taken over while acquiring (one line each, for the log).
    pub taken_over: Vec<String>,
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.path);
    }
}

fn lock_name(tag: &str) -> String {
    format!(".lock-{tag}.json")
}

/// The tag of a lock file name, if it is one.
fn tag_of(name: &str) -> Option<&str> {
    name.strip_prefix(".lock-")?.strip_suffix(".json")
}

/// Whether runs tagged `a` and `b` may not share a folder: the same shard, or either one
/// unsharded (`all`) or a merge. Distinct shards write distinct points and temp folders.
fn conflicts(a: &str, b: &str) -> bool {
    let exclusive = |t: &str| t == "all" || t == MERGE_TAG;
    a == b || exclusive(a) || exclusive(b)
}

/// This machine's name (Linux `/proc`, else `$HOSTNAME`).
fn host_name() -> String {
    fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// Whether `h` is certainly dead: same host, and (where `/proc` exists) no such process.
/// A holder on another host, or on a system without `/proc`, counts as alive.
fn is_stale(h: &Holder) -> bool {
    h.host == host_name()
        && Path::new("/proc/self").exists()
        && !Path::new(&format!("/proc/{}", h.pid)).exists()
}

fn unix_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
}

/// Reads a lock file: `Ok(None)` if it vanished meanwhile.
fn read_holder(path: &Path) -> Result<Option<Holder>, StoreError> {
    match fs::read_to_string(path) {
        Ok(text) => serde_json::from_str(&text)
            .map(Some)
            .map_err(|_| StoreError::Locked {
                dir: path.parent().unwrap_or(Path::new(".")).to_path_buf(),
                holder: format!(
                    "an unreadable lock file {} (a run starting now?)",
                    path.display()
                ),
                file: path.to_path_buf(),
            }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(StoreError::Io {
            path: path.to_path_buf(),
            source: e,
        }),
    }
}

impl Lock {
    /// Takes the lock of shard `tag` on folder `root` (created if needed): refuses, naming the
    /// holder, while a live conflicting run holds one; takes over stale ones.
    pub fn acquire(root: &Path, tag: &str) -> Result<Self, StoreError> {
        fs::create_dir_all(root).map_err(|source| StoreError::Unwritable {
            dir: root.to_path_buf(),
            source,
        })?;
        let path = root.join(lock_name(tag));
        let me = Holder::this_process(tag);
        let text = serde_json::to_string_pretty(&me).unwrap_or_default();
        let mut taken_over = Vec::new();
        loop {
            match fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    store::io(
                        &path,
                        f.write_all(text.as_bytes()).and_then(|()| f.sync_all()),
                    )?;
                    break;
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    Self::take_over_if_stale(&path, &mut taken_over)?;
                }
                Err(source) => {
                    return Err(StoreError::Unwritable {
                        dir: root.to_path_buf(),
                        source,
                    })
                }
            }
        }
        // Then the other shards' locks: an unsharded run or a merge excludes every other run
        // (on refusal, dropping `lock` removes the file just made).
        let mut lock = Self { path, taken_over };
        for entry in store::io(root, fs::read_dir(root))? {
            let entry = store::io(root, entry)?;
            let name = entry.file_name().to_string_lossy().into_owned();
            match tag_of(&name) {
                Some(other) if other != tag && conflicts(tag, other) => {
                    Self::take_over_if_stale(&entry.path(), &mut lock.taken_over)?;
                }
                _ => {}
            }
        }
        Ok(lock)
    }

    /// Removes the lock file at `path` if its holder is dead (noting it), else refuses.
    fn take_over_if_stale(path: &Path, notes: &mut Vec<String>) -> Result<(), StoreError> {
        let Some(h) = read_holder(path)? else {
            return Ok(());
        };
        if !is_stale(&h) {
            return Err(StoreError::Locked {
                dir: path.parent().unwrap_or(Path::new(".")).to_path_buf(),
                holder: h.to_string(),
                file: path.to_path_buf(),
            });
        }
        store::io(
            path,
            fs::remove_file(path).or_else(|e| match e.kind() {
                std::io::ErrorKind::NotFound => Ok(()),
                _ => Err(e),
            }),
        )?;
        notes.push(format!(
            "took over the stale lock {} of a {h} (no such process now)",
            path.display()
        ));
        Ok(())
    }

    /// Whether a live run other than this one holds any lock on `root` (before `--force`
    /// moves the folder aside).
    pub fn others_alive(&self, root: &Path) -> Result<Option<Holder>, StoreError> {
        for entry in store::io(root, fs::read_dir(root))? {
            let entry = store::io(root, entry)?;
            let name = entry.file_name().to_string_lossy().into_owned();
            if tag_of(&name).is_some() && entry.path() != self.path {
                if let Some(h) = read_holder(&entry.path())? {
                    if !is_stale(&h) {
                        return Ok(Some(h));
                    }
                }
            }
        }
        Ok(None)
    }

    /// Moves the lock file into `root` (after `--force` renamed the folder it was in aside).
    pub fn move_from(&mut self, aside: &Path, root: &Path) -> Result<(), StoreError> {
        let name = self.path.file_name().map(PathBuf::from).unwrap_or_default();
        let (from, to) = (aside.join(&name), root.join(&name));
        store::io(root, fs::create_dir_all(root))?;
        store::io(&from, fs::rename(&from, &to))?;
        self.path = to;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_run_refused_stale_lock_taken_over_released_on_drop() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("out");
        let held = Lock::acquire(&root, "1of2").unwrap();
        // The same shard and an unsharded run are refused, naming the holder.
        for tag in ["1of2", "all", MERGE_TAG] {
            let e = Lock::acquire(&root, tag).unwrap_err().to_string();
            assert!(e.contains(&format!("pid {}", std::process::id())), "{e}");
            assert!(e.contains("1of2 run"), "{e}");
        }
        // Another shard may run beside it.
        let other = Lock::acquire(&root, "2of2").unwrap();
        drop(other);
        drop(held);
        assert!(!root.join(".lock-1of2.json").exists(), "released on drop");

        // A lock left by a dead process on this host is taken over.
        let dead = Holder {
            shard: "all".into(),
            pid: u32::MAX - 1,
            host: host_name(),
            started_unix: 1,
        };
        fs::write(
            root.join(".lock-all.json"),
            serde_json::to_string(&dead).unwrap(),
        )
        .unwrap();
        let lock = Lock::acquire(&root, "2of2").unwrap();
        assert_eq!(lock.taken_over.len(), 1, "{:?}", lock.taken_over);
        assert!(lock.taken_over[0].contains("stale"));
        assert!(!root.join(".lock-all.json").exists());
        // One on another host cannot be judged: refused.
        let far = Holder {
            host: "elsewhere".into(),
            ..dead
        };
        fs::write(
            root.join(".lock-all.json"),
            serde_json::to_string(&far).unwrap(),
        )
        .unwrap();
        let e = Lock::acquire(&root, "1of2").unwrap_err().to_string();
        assert!(e.contains("host elsewhere"), "{e}");
    }
}
