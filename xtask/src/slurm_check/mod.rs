//! `cargo xtask slurm-check`: the sweep's emitted Slurm scripts on a real single-node Slurm
//! (docs/sweep.md, *Slurm check*).
//!
//! Brings up munged, slurmctld and slurmd on localhost ([`cluster`]), emits the scripts of a
//! smoke-sized sweep with `--emit-slurm`, submits them with the generated `submit.sh`, cancels
//! one collision task while it runs (`scancel`) and sends another the time-limit warning
//! (`scancel --signal=USR1`, which makes the task requeue itself), resubmits, waits for the
//! array and the merge ([`queue`]), and checks that points and fitted constants equal those of
//! a local unsharded run of the same config ([`compare`]). The daemons are stopped at the end,
//! also on failure.

mod cluster;
mod compare;
mod log;
mod queue;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use clap::Args;

use cluster::{output, Cluster};
pub use log::CheckError;
use log::{log, started};
use queue::{final_state, wait_until, Task};

/// `cargo xtask slurm-check` options.
#[derive(Args, Debug)]
pub struct SlurmCheckArgs {
    /// Work folder (config, daemon state and logs, the sweeps, the scripts); emptied first.
    #[arg(long, value_name = "DIR", default_value = "target/slurm-check")]
    pub work: PathBuf,
    /// Give up (and tear down) after this many seconds in any one wait.
    #[arg(long, value_name = "S", default_value_t = 300)]
    pub timeout_s: u64,
    /// Fail instead of running `apt-get install slurm-wlm` when Slurm is missing.
    #[arg(long)]
    pub no_install: bool,
}

/// Steps per collision of the check's sweep: long enough (about 10 s on one core) for a task
/// to be caught running and cancelled.
const CHECK_MAX_STEPS: u64 = 100_000;

/// The smoke preset with a longer step cap and a settle window beyond it, so every collision
/// runs to the cap (same physics settings otherwise).
fn check_config() -> Result<String, CheckError> {
    let src = crate::sweep::config::ConfigSource::locate("smoke")
        .map_err(|e| CheckError::Step(e.to_string()))?;
    let mut text = String::new();
    for line in src.text.lines() {
        if line.trim_start().starts_with("max_steps") {
            text.push_str(&format!(
                "max_steps = {CHECK_MAX_STEPS}\nsettle_window_tc = 1e6\n"
            ));
        } else if line.trim_start().starts_with("name =") {
            text.push_str("name = \"slurm-check\"\n");
        } else {
            text.push_str(line);
            text.push('\n');
        }
    }
    Ok(text)
}

/// The check: `cargo xtask slurm-check`.
pub fn run(a: SlurmCheckArgs) -> Result<(), String> {
    started();
    let t = Instant::now();
    let r = check(&a);
    match &r {
        Ok(()) => log(&format!(
            "PASSED in {:.1} s (install, daemons, local run, cluster run)",
            t.elapsed().as_secs_f64()
        )),
        Err(e) => log(&format!(
            "FAILED after {:.1} s: {e} (logs in {})",
            t.elapsed().as_secs_f64(),
            a.work.display()
        )),
    }
    r.map_err(|e| e.to_string())
}

fn check(a: &SlurmCheckArgs) -> Result<(), CheckError> {
    let timeout = Duration::from_secs(a.timeout_s);
    cluster::ensure_installed(!a.no_install)?;
    let exe = std::env::current_exe()
        .map_err(|e| CheckError::Step(format!("locating the xtask binary: {e}")))?;
    let w = std::path::absolute(&a.work).unwrap_or_else(|_| a.work.clone());
    fresh_work_dir(&w)?;
    let c = Cluster::start(&w.join("slurm"), timeout)?;
    let cfg = w.join("slurm-check.toml");
    std::fs::write(&cfg, check_config()?)
        .map_err(|e| CheckError::Step(format!("writing {}: {e}", cfg.display())))?;

    // The reference: one local, unsharded run of the same config with the same binary.
    let local = w.join("local");
    let tl = Instant::now();
    output(
        Command::new(&exe)
            .args(sweep_args(&cfg, &local))
            .arg("--quiet"),
    )?;
    log(&format!(
        "local unsharded run done in {:.1} s: {}",
        tl.elapsed().as_secs_f64(),
        local.display()
    ));

    let out = w.join("cluster");
    let scripts = w.join("scripts");
    let emitted = output(
        c.cmd(&exe.display().to_string())
            .args(sweep_args(&cfg, &out))
            .arg("--emit-slurm")
            .arg(&scripts),
    )?;
    for l in emitted.lines() {
        log(&format!("emit: {l}"));
    }
    // Without --threads the scripts take --cpus-per-task from sinfo: the node's CPUs.
    let want = format!("#SBATCH --cpus-per-task={}", c.cpus);
    let collide_sbatch =
        std::fs::read_to_string(scripts.join("collide.sbatch")).unwrap_or_default();
    if !collide_sbatch.contains(&want) {
        return Err(CheckError::Step(format!(
            "collide.sbatch does not ask for the node's CPUs ({want})"
        )));
    }
    let (prep, coll, merge) = submit(&c, &exe, &w, &scripts)?;

    // Catch collision task 1 running and cancel it; send task 2 the time-limit warning.
    let running = |ts: &[Task], id: &str| ts.iter().any(|t| t.id == id && t.state == "RUNNING");
    let (t1, t2) = (format!("{coll}_1"), format!("{coll}_2"));
    wait_until(&c, &[&coll], timeout, "collide task 1 running", |ts| {
        running(ts, &t1)
    })?;
    wait_for_collision(&out, "1of2", timeout)?;
    output(c.cmd("scancel").arg(&t1))?;
    log(&format!("scancel {t1} (while its collision runs)"));
    wait_until(&c, &[&coll], timeout, "collide task 2 running", |ts| {
        running(ts, &t2)
    })?;
    wait_for_collision(&out, "2of2", timeout)?;
    output(c.cmd("scancel").args(["--signal=USR1", "--batch", &t2]))?;
    log(&format!(
        "scancel --signal=USR1 --batch {t2} (the warning --signal sends before the time limit)"
    ));
    // Slurm holds a requeued job back for about two minutes (BeginTime): releasing it early
    // makes slurmd refuse the launch ("already killed"), so the check waits like a user would.
    wait_until(&c, &[&coll], timeout, "task 2 requeued", |ts| {
        ts.iter().any(|t| t.id == t2 && t.state == "PENDING")
    })?;
    log(&format!(
        "{t2} requeued itself; waiting for Slurm's requeue delay (about 2 min)"
    ));
    let ids = [prep.as_str(), coll.as_str(), merge.as_str()];
    wait_until(
        &c,
        &ids,
        timeout,
        "the array to finish and the merge to be stuck",
        |ts| {
            !ts.is_empty()
                && ts
                    .iter()
                    .all(|t| t.id == merge && t.reason == "DependencyNeverSatisfied")
        },
    )?;
    expect_state(&c, &coll, Some(1), "CANCELLED")?;
    expect_state(&c, &coll, Some(2), "COMPLETED")?;
    if out.join("report").exists() {
        return Err(CheckError::Step(
            "a report exists although a collision task was cancelled".into(),
        ));
    }
    output(c.cmd("scancel").arg(&merge))?;
    log(&format!(
        "merge {merge} can never start (task 1 cancelled): scancel {merge}; resubmitting"
    ));

    let (prep2, coll2, merge2) = submit(&c, &exe, &w, &scripts)?;
    let ids2 = [prep2.as_str(), coll2.as_str(), merge2.as_str()];
    wait_until(&c, &ids2, timeout, "the resubmitted sweep", |ts| {
        ts.is_empty()
    })?;
    expect_state(&c, &merge2, None, "COMPLETED")?;
    expect_state(&c, &coll2, Some(1), "COMPLETED")?;
    log("finished jobs (jobcomp log, what sacct shows with accounting):");
    for l in queue::finished(&c) {
        log(&format!("  {l}"));
    }
    show_task_log(&w, &format!("slurm-collide-{coll}_2.out"));
    let n = compare::same_results(&local, &out)?;
    log(&format!(
        "points and fitted constants equal the local unsharded run's: {n} files compared \
         ({} against {})",
        out.display(),
        local.display()
    ));
    drop(c);
    Ok(())
}

/// Marker of a folder this check made (only such a folder is emptied).
const MARKER: &str = ".slurm-check";

/// Empties `w` if this check made it (or it is empty or missing), else refuses naming it.
fn fresh_work_dir(w: &Path) -> Result<(), CheckError> {
    let empty = std::fs::read_dir(w).map_or(true, |mut d| d.next().is_none());
    if !empty {
        if !w.join(MARKER).is_file() {
            return Err(CheckError::Step(format!(
                "--work {} is not empty and was not made by slurm-check (no {MARKER} in it): \
                 give an empty or new folder",
                w.display()
            )));
        }
        std::fs::remove_dir_all(w)
            .map_err(|e| CheckError::Step(format!("emptying {}: {e}", w.display())))?;
    }
    std::fs::create_dir_all(w)
        .and_then(|()| std::fs::write(w.join(MARKER), b"made by cargo xtask slurm-check\n"))
        .map_err(|e| CheckError::Step(format!("creating {}: {e}", w.display())))
}

/// Waits until shard `tag`'s collision has run for a second (its staging folder
/// `points/<id>.tmp-<tag>` exists).
fn wait_for_collision(out: &Path, tag: &str, timeout: Duration) -> Result<(), CheckError> {
    let t = Instant::now();
    let suffix = format!(".tmp-{tag}");
    loop {
        let staged = std::fs::read_dir(out.join("points")).is_ok_and(|d| {
            d.filter_map(Result::ok)
                .any(|e| e.file_name().to_string_lossy().ends_with(&suffix))
        });
        if staged {
            std::thread::sleep(Duration::from_secs(1));
            log(&format!("shard {tag}'s collision is running"));
            return Ok(());
        }
        if t.elapsed() > timeout {
            return Err(CheckError::Step(format!(
                "timed out waiting for shard {tag}'s collision to start"
            )));
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// `sweep --preset CFG --out OUT --yes`.
fn sweep_args(cfg: &Path, out: &Path) -> Vec<String> {
    vec![
        "sweep".into(),
        "--preset".into(),
        cfg.display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--yes".into(),
    ]
}

/// Runs `bash scripts/submit.sh` in `w` (where the job logs go); returns the three job ids.
fn submit(
    c: &Cluster,
    exe: &Path,
    w: &Path,
    scripts: &Path,
) -> Result<(String, String, String), CheckError> {
    let said = output(
        c.cmd("bash")
            .arg(scripts.join("submit.sh"))
            .current_dir(w)
            .env("XTASK", exe),
    )?;
    for l in said.lines() {
        log(&format!("submit.sh: {l}"));
    }
    // "submitted: prepare P, collide C (array of N), merge M"
    let line = said
        .lines()
        .find(|l| l.starts_with("submitted:"))
        .ok_or_else(|| CheckError::Step(format!("submit.sh printed no job ids: {said}")))?;
    let id_after = |key: &str| {
        line.split(key)
            .nth(1)
            .and_then(|r| {
                r.split(|ch: char| !ch.is_ascii_digit())
                    .find(|s| !s.is_empty())
            })
            .map(str::to_string)
            .ok_or_else(|| CheckError::Step(format!("no {key} job id in: {line}")))
    };
    Ok((
        id_after("prepare ")?,
        id_after("collide ")?,
        id_after("merge ")?,
    ))
}

fn expect_state(c: &Cluster, job: &str, task: Option<u32>, want: &str) -> Result<(), CheckError> {
    let name = match task {
        Some(t) => format!("{job}_{t}"),
        None => job.to_string(),
    };
    let got = final_state(c, job, task);
    log(&format!(
        "{name}: {}",
        got.as_deref().unwrap_or("no record")
    ));
    if got.as_deref() != Some(want) {
        return Err(CheckError::Step(format!(
            "{name} ended {} instead of {want}",
            got.as_deref().unwrap_or("without a record")
        )));
    }
    Ok(())
}

/// Logs a task's output file (e.g. the requeued task's signal and requeue lines).
fn show_task_log(w: &Path, name: &str) {
    let text = std::fs::read_to_string(w.join(name)).unwrap_or_default();
    log(&format!("{name}:"));
    for l in text.lines().filter(|l| {
        l.contains("USR1") || l.contains("requeue") || l.contains("shard") || l.contains("point")
    }) {
        log(&format!("  {l}"));
    }
}
