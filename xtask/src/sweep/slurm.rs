//! `--emit-slurm DIR`: job scripts that run a sweep on a Slurm cluster with shared storage.
//!
//! Three array/single jobs chained by dependencies: `prepare` (one task per material: the BCCA
//! and compression chains), `collide` (one task per shard of the points; each finds the
//! pebbles already made), `merge` (the report). Every task writes into the same results folder,
//! which the atomic per-unit publication makes safe (see `store.rs`); a failed or pre-empted task
//! can simply be resubmitted, as it skips what is done. The long tasks ask Slurm for a warning
//! signal before their time limit, forward it to the sweep (which checkpoints) and requeue
//! themselves (`docs/sweep.md`, *Sharding and clusters*).

use std::path::{Path, PathBuf};

use super::config::SweepConfig;
use super::cost;
use super::grid::{Grid, Shard};
use super::store::{self, StoreError};

/// Seconds before the time limit at which Slurm sends the warning signal (`--signal`).
pub const WARN_BEFORE_LIMIT_S: u64 = 300;

/// What `--emit-slurm` wrote.
#[derive(Debug, Clone)]
pub struct SlurmFiles {
    /// Written files.
    pub files: Vec<PathBuf>,
    /// Collision shards (array size).
    pub shards: usize,
    /// The cost summary printed with the scripts (also in `DIR/cost.txt`).
    pub cost_summary: String,
}

/// Options of the emitted scripts.
#[derive(Debug, Clone)]
pub struct SlurmOptions {
    /// Results folder on shared storage (absolute is best).
    pub out: PathBuf,
    /// Collision shards; `None`: one per point.
    pub shards: Option<usize>,
    /// Threads per task (`--cpus-per-task`).
    pub cpus_per_task: usize,
    /// Where `cpus_per_task` came from, for the scripts' comment (e.g. "--threads").
    pub cpus_from: String,
}

/// Why `--emit-slurm` wrote nothing.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    /// The scripts' folder lies inside the results folder, which the prepare job would then
    /// refuse as "not a sweep results folder" only once it runs on the cluster.
    #[error(
        "--emit-slurm {dir} lies inside the results folder --out {out}: put the scripts \
         elsewhere (e.g. beside it)"
    )]
    InsideOut {
        /// The scripts' folder.
        dir: PathBuf,
        /// The results folder.
        out: PathBuf,
    },
    /// `--cpus-per-task` of 0.
    #[error("--threads {0}: must be >= 1 (it becomes --cpus-per-task)")]
    NoCpus(usize),
    /// Writing a file failed.
    #[error(transparent)]
    Store(#[from] StoreError),
}

/// The default `--cpus-per-task` when `--threads` is not given: the smallest node's CPU count
/// from `sinfo` where Slurm answers, else this machine's cores; with where it came from.
pub fn default_cpus_per_task() -> (usize, String) {
    let sinfo = std::process::Command::new("sinfo")
        .args(["-h", "-o", "%c"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| {
            String::from_utf8_lossy(&o.stdout)
                .split_whitespace()
                .filter_map(|w| w.trim_end_matches('+').parse::<usize>().ok())
                .filter(|&c| c > 0)
                .min()
        });
    if let Some(c) = sinfo {
        return (c, "the smallest node `sinfo` lists".into());
    }
    let n = std::thread::available_parallelism().map_or(1, |n| n.get());
    (
        n,
        "the cores of the machine that emitted the scripts".into(),
    )
}

/// `p` made absolute with its existing part's symlinks resolved, for the inside-test.
fn resolved(p: &Path) -> PathBuf {
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let mut head = abs.clone();
    let mut tail = Vec::new();
    while !head.exists() {
        match (head.file_name().map(|n| n.to_os_string()), head.parent()) {
            (Some(name), Some(parent)) => {
                tail.push(name);
                head = parent.to_path_buf();
            }
            _ => return abs,
        }
    }
    let mut r = head.canonicalize().unwrap_or(head);
    r.extend(tail.iter().rev());
    r
}

/// `s` quoted for bash (single quotes; an inner `'` as `'\''`).
fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// A Slurm `--time` of `h` hours, rounded up to whole minutes (at least one).
fn slurm_time(h: f64) -> String {
    let min = (h * 60.0).ceil().max(1.0) as u64;
    format!("{}:{:02}:00", min / 60, min % 60)
}

/// The time limit to ask for a task expected to take `expected_h`: twice that (the model's
/// worst error on its calibration runs is a factor 2.15) plus ten minutes.
fn time_limit(expected_h: f64) -> String {
    slurm_time(2.0 * expected_h + 10.0 / 60.0)
}

/// Bash for a task: run the sweep in the background, forward USR1 (Slurm's warning before the
/// time limit) and TERM (scancel, pre-emption), remove this task's lock, requeue after USR1.
fn runner_function(out: &str) -> String {
    format!(
        r#"# Runs the sweep in the background so that this shell catches Slurm's signals. USR1 comes
# {WARN_BEFORE_LIMIT_S} s before the time limit (--signal above): it is forwarded to the sweep, which
# checkpoints its running points and exits; the task then requeues itself (scontrol requeue) and
# resumes where it stopped. TERM (scancel, pre-emption) is forwarded without requeue: resubmit
# with submit.sh, which skips what is done.
OUT={out}
run_sweep() {{
    requeue=0
    "$@" &
    child=$!
    trap 'echo "$(date -u +%FT%TZ) USR1: time limit near; forwarded to the sweep, then requeue"; requeue=1; kill -USR1 "$child" 2>/dev/null || true' USR1
    trap 'echo "$(date -u +%FT%TZ) TERM: stopping the sweep"; kill -TERM "$child" 2>/dev/null || true' TERM
    set +e
    while :; do
        wait "$child"
        rc=$?
        kill -0 "$child" 2>/dev/null || break
    done
    set -e
    # A sweep killed by the signal leaves its lock; it is dead, so remove it (a requeued task on
    # another node could not judge it stale).
    for lock in "$OUT"/.lock-*.json; do
        [ -e "$lock" ] || continue
        if grep -Eq "\"pid\": *$child[^0-9]" "$lock" && grep -Fq "\"$(hostname)\"" "$lock"; then
            rm -f "$lock"
        fi
    done
    if [ "$requeue" = 1 ]; then
        job="${{SLURM_ARRAY_JOB_ID:-}}"
        if [ -n "$job" ]; then job="${{job}}_${{SLURM_ARRAY_TASK_ID}}"; else job="$SLURM_JOB_ID"; fi
        echo "$(date -u +%FT%TZ) requeueing $job"
        scontrol requeue "$job"
    fi
    exit "$rc"
}}
"#
    )
}

/// Expected hours of each collision shard on `cpus` cores (step-count model, ideal scaling).
fn shard_hours(cfg: &SweepConfig, grid: &Grid, shards: usize, cpus: usize) -> Vec<f64> {
    (1..=shards)
        .map(|k| {
            let ms: f64 = grid
                .shard_points(Shard { k, n: shards })
                .iter()
                .map(|p| cost::expected_point_monomer_steps(cfg, p))
                .sum();
            ms / (cost::PER_CORE_MSPS * cpus as f64) / 3600.0
        })
        .collect()
}

/// Writes `DIR/{sweep.toml, prepare.sbatch, collide.sbatch, merge.sbatch, submit.sh, cost.txt}`.
pub fn emit(
    dir: &Path,
    cfg: &SweepConfig,
    config_text: &str,
    opts: &SlurmOptions,
) -> Result<SlurmFiles, SlurmError> {
    let (dir_r, out_r) = (resolved(dir), resolved(&opts.out));
    if dir_r.starts_with(&out_r) {
        return Err(SlurmError::InsideOut {
            dir: dir_r,
            out: out_r,
        });
    }
    let cpus = opts.cpus_per_task;
    if cpus == 0 {
        return Err(SlurmError::NoCpus(cpus));
    }
    let grid = Grid::new(cfg);
    let shards = opts
        .shards
        .unwrap_or(grid.points.len())
        .clamp(1, grid.points.len().max(1));
    let n_mat = cfg.materials.len().max(1);
    // Absolute, so the jobs find the frozen config whatever directory Slurm starts them in.
    let cfg_path = std::path::absolute(dir)
        .unwrap_or_else(|_| dir.to_path_buf())
        .join("sweep.toml");
    let out = sh_quote(&opts.out.display().to_string());
    let cfg_file = sh_quote(&cfg_path.display().to_string());

    let plan = cost::plan(cfg);
    let per_core_h = |ms: f64| ms / cost::PER_CORE_MSPS / 3600.0;
    let prep_h = per_core_h(plan.compression_monomer_steps / n_mat as f64) / cpus as f64;
    let hours = shard_hours(cfg, &grid, shards, cpus);
    let collide_h = hours.iter().copied().fold(0.0, f64::max);
    let header = |name: &str, array: Option<usize>, expected_h: Option<f64>| {
        let mut h = format!(
            "#!/bin/bash\n# Generated by `cargo xtask sweep --emit-slurm` for sweep '{}'.\n\
             # Edit the #SBATCH lines for your cluster (partition, account, time limit).\n\
             # --cpus-per-task={cpus} is taken from {}; the sweep's --threads follows it\n\
             # ($SLURM_CPUS_PER_TASK), so to change it edit only that line (or re-emit with\n\
             # --threads N).\n",
            cfg.name, opts.cpus_from
        );
        if let Some(e) = expected_h {
            h.push_str(&format!(
                "# Expected {e:.3} h per task (step-count model at {:.0e} monomer-steps/s per \
                 core, ideal\n# scaling; docs/sweep.md, cost model); --time asks for twice \
                 that plus 10 min. Per point:\n# cost.txt.\n",
                cost::PER_CORE_MSPS
            ));
        }
        h.push_str(&format!(
            "#SBATCH --job-name=pebble-{name}\n#SBATCH --cpus-per-task={cpus}\n"
        ));
        if name == "collide" {
            // docs/sweep.md, cluster recipe: one point in flight per thread, each at most
            // ~215 MB (a 2 x 68 945-monomer eight-cell collision, measured max RSS).
            h.push_str("#SBATCH --mem-per-cpu=512M\n");
        }
        match expected_h {
            Some(e) => h.push_str(&format!(
                "#SBATCH --time={}\n#SBATCH --signal=B:USR1@{WARN_BEFORE_LIMIT_S}\n\
                 #SBATCH --requeue\n#SBATCH --open-mode=append\n",
                time_limit(e)
            )),
            None => h.push_str("#SBATCH --time=0:30:00\n"),
        }
        match array {
            Some(n) => h.push_str(&format!(
                "#SBATCH --array=1-{n}\n#SBATCH --output=slurm-{name}-%A_%a.out\n"
            )),
            None => h.push_str(&format!("#SBATCH --output=slurm-{name}-%j.out\n")),
        }
        h.push_str(&format!(
            "set -euo pipefail\n\
             # The release binary, built once on a login node: cargo build --release -p xtask\n\
             XTASK=\"${{XTASK:-target/release/xtask}}\"\n\
             THREADS=\"${{SLURM_CPUS_PER_TASK:-{cpus}}}\"\n"
        ));
        h
    };
    let prepare = format!(
        "{}{}run_sweep \"$XTASK\" sweep --preset {cfg_file} --out \"$OUT\" --prepare-only \\\n    \
         --shard \"$SLURM_ARRAY_TASK_ID/{n_mat}\" --threads \"$THREADS\" --yes\n",
        header("prepare", Some(n_mat), Some(prep_h)),
        runner_function(&out)
    );
    let collide = format!(
        "{}{}run_sweep \"$XTASK\" sweep --preset {cfg_file} --out \"$OUT\" \\\n    \
         --shard \"$SLURM_ARRAY_TASK_ID/{shards}\" --threads \"$THREADS\" --yes\n",
        header("collide", Some(shards), Some(collide_h)),
        runner_function(&out)
    );
    let merge = format!(
        "{}\"$XTASK\" sweep --merge --out {out} --threads \"$THREADS\"\n",
        header("merge", None, None)
    );
    let d = sh_quote(
        &std::path::absolute(dir)
            .unwrap_or_else(|_| dir.to_path_buf())
            .display()
            .to_string(),
    );
    let submit = format!(
        "#!/bin/bash\n# Submits the three stages with dependencies; run from the workspace root.\n\
         # Rerun it after a cancelled or failed task: finished units are skipped (first\n\
         # scancel a merge left pending with reason DependencyNeverSatisfied).\n\
         set -euo pipefail\n\
         prep=$(sbatch --parsable {d}/prepare.sbatch)\n\
         coll=$(sbatch --parsable --dependency=afterok:$prep {d}/collide.sbatch)\n\
         merge=$(sbatch --parsable --dependency=afterok:$coll {d}/merge.sbatch)\n\
         echo \"submitted: prepare $prep, collide $coll (array of {shards}), merge $merge\"\n\
         echo \"watch with: squeue -j $prep,$coll,$merge; sacct -j $prep,$coll,$merge\"\n"
    );
    let cost_summary = format!(
        "{}\nper task on {cpus} cores: prepare {:.3} h (the slowest material), collide {:.3} h \
         (the slowest of {shards} shards); --time {} and {}\n",
        plan.describe_expected(None, cpus),
        prep_h,
        collide_h,
        time_limit(prep_h),
        time_limit(collide_h)
    );
    let cost_txt = format!(
        "# Expected cost of sweep '{}' (cargo xtask sweep --plan); docs/sweep.md, cost model.\n\
         {cost_summary}\n{}",
        cfg.name,
        cost::point_table(cfg)
    );
    let mut files = Vec::new();
    for (name, text) in [
        ("sweep.toml", config_text.to_string()),
        ("prepare.sbatch", prepare),
        ("collide.sbatch", collide),
        ("merge.sbatch", merge),
        ("submit.sh", submit),
        ("cost.txt", cost_txt),
    ] {
        let p = dir.join(name);
        store::write_atomic(&p, text.as_bytes())?;
        #[cfg(unix)]
        if name.ends_with(".sh") || name.ends_with(".sbatch") {
            use std::os::unix::fs::PermissionsExt;
            store::io(
                &p,
                std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)),
            )?;
        }
        files.push(p);
    }
    Ok(SlurmFiles {
        files,
        shards,
        cost_summary,
    })
}

#[cfg(test)]
mod tests {
    use super::super::config::ConfigSource;
    use super::*;

    fn opts(out: PathBuf, cpus: usize) -> SlurmOptions {
        SlurmOptions {
            out,
            shards: Some(12),
            cpus_per_task: cpus,
            cpus_from: "a test".into(),
        }
    }

    #[test]
    fn emits_an_array_per_stage() {
        let src = ConfigSource::locate("paper").unwrap();
        let cfg = src.parse().unwrap();
        let dir = tempfile::tempdir().unwrap();
        let f = emit(dir.path(), &cfg, &src.text, &opts("/shared/out".into(), 4)).unwrap();
        assert_eq!(f.shards, 12);
        let collide = std::fs::read_to_string(dir.path().join("collide.sbatch")).unwrap();
        assert!(collide.contains("#SBATCH --array=1-12"));
        assert!(collide.contains("--shard \"$SLURM_ARRAY_TASK_ID/12\""));
        assert!(collide.contains("#SBATCH --cpus-per-task=4"));
        assert!(collide.contains("THREADS=\"${SLURM_CPUS_PER_TASK:-4}\""));
        assert!(collide.contains("#SBATCH --signal=B:USR1@300"));
        assert!(collide.contains("#SBATCH --mem-per-cpu=512M"));
        assert!(collide.contains("scontrol requeue"));
        let prep = std::fs::read_to_string(dir.path().join("prepare.sbatch")).unwrap();
        assert!(prep.contains("--prepare-only") && prep.contains("--array=1-2"));
        let merge = std::fs::read_to_string(dir.path().join("merge.sbatch")).unwrap();
        // Not an array: its log name carries the job id only.
        assert!(merge.contains("--output=slurm-merge-%j.out"), "{merge}");
        assert!(!merge.contains("%a") && !merge.contains("--array"));
        let submit = std::fs::read_to_string(dir.path().join("submit.sh")).unwrap();
        assert!(submit.contains("afterok"));
        let copied = ConfigSource::locate(&dir.path().join("sweep.toml").display().to_string())
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(copied, cfg);
        let cost = std::fs::read_to_string(dir.path().join("cost.txt")).unwrap();
        // One line per point of the paper grid (96) under the header.
        let rows = cost
            .lines()
            .filter(|l| l.starts_with("ice_") || l.starts_with("silicate_"));
        assert_eq!(rows.count(), 96, "{cost}");
    }

    #[test]
    fn refuses_scripts_inside_the_results_folder() {
        let src = ConfigSource::locate("smoke").unwrap();
        let cfg = src.parse().unwrap();
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("out");
        for inside in [out.clone(), out.join("slurm"), out.join("a/b")] {
            let e = emit(&inside, &cfg, &src.text, &opts(out.clone(), 1)).unwrap_err();
            let msg = e.to_string();
            assert!(matches!(e, SlurmError::InsideOut { .. }), "{msg}");
            assert!(msg.contains("out") && msg.contains("--emit-slurm"), "{msg}");
            assert!(
                !inside.exists(),
                "nothing written into {}",
                inside.display()
            );
        }
        // Beside it is fine.
        emit(&root.path().join("slurm"), &cfg, &src.text, &opts(out, 1)).unwrap();
    }

    #[test]
    fn time_limits_round_up_to_minutes() {
        assert_eq!(slurm_time(0.0), "0:01:00");
        assert_eq!(slurm_time(1.51), "1:31:00");
        // 2 x 1 h + 10 min.
        assert_eq!(time_limit(1.0), "2:10:00");
    }
}
