//! The sweep's store never reports from incomplete or corrupted data (issue 21 §1), on the
//! `smoke` preset: each kind of stored file of a finished sweep deleted, truncated, edited or
//! garbled is noticed on the rerun, the point (or pebble, or report) is redone, and the final
//! results equal the untouched run's.

use std::path::Path;

use xtask::sweep::grid::{Grid, Shard};
use xtask::sweep::lock::{Holder, Lock};
use xtask::sweep::runner::{self, Outcome};
use xtask::sweep::stages::CrateStages;

mod common;
use common::{opts, smoke};

/// The deterministic results: every point's measurements and the fits.
fn results(out: &Path) -> (String, String, String) {
    let read = |f: &str| std::fs::read_to_string(out.join(f)).expect(f);
    let fits: serde_json::Value = serde_json::from_str(&read("results/fits.json")).expect("fits");
    (
        read("results/fit-data.csv"),
        fits.to_string(),
        read("results/points.csv")
            .lines()
            .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string() + "\n")
            .collect(),
    )
}

/// Damage that a rerun must notice: (what, file under OUT, how, what the log must name).
type Damage = (&'static str, String, fn(&Path), String);

fn truncate(p: &Path) {
    let b = std::fs::read(p).expect("read");
    std::fs::write(p, &b[..b.len() / 2]).expect("write");
}
fn edit(p: &Path) {
    let t = std::fs::read_to_string(p).expect("read");
    let i = t.find(|c: char| c.is_ascii_digit()).expect("a digit");
    let d = if &t[i..=i] == "7" { "8" } else { "7" };
    std::fs::write(p, format!("{}{d}{}", &t[..i], &t[i + 1..])).expect("write");
}
fn garble(p: &Path) {
    std::fs::write(p, "{ not json").expect("write");
}
fn delete(p: &Path) {
    std::fs::remove_file(p).expect("remove");
}

#[test]
fn damaged_stored_files_are_redone_and_results_unchanged() {
    let (src, cfg) = smoke();
    let grid = Grid::new(&cfg);
    let tmp = tempfile::tempdir().expect("tempdir");
    let a = tmp.path().join("a");
    let first = runner::run_sweep(&src, &cfg, &opts(&a), &CrateStages).expect("smoke sweep");
    assert!(matches!(first, Outcome::Report(_)));
    let want = results(&a);
    let (pid, bid) = (grid.points[0].id(), grid.points[0].pebble.id());
    let point = format!("points/{pid}");
    let pebble = format!("pebbles/{bid}");
    let cases: Vec<Damage> = vec![
        (
            "deleted result.json",
            format!("{point}/result.json"),
            delete,
            pid.clone(),
        ),
        (
            "truncated result.json",
            format!("{point}/result.json"),
            truncate,
            pid.clone(),
        ),
        (
            "edited result.json",
            format!("{point}/result.json"),
            edit,
            pid.clone(),
        ),
        (
            "garbled summary.json",
            format!("{point}/summary.json"),
            garble,
            pid.clone(),
        ),
        (
            "edited summary.json",
            format!("{point}/summary.json"),
            edit,
            pid.clone(),
        ),
        (
            "truncated series",
            format!("{point}/sweep_connections.csv"),
            truncate,
            pid.clone(),
        ),
        (
            "deleted checksums",
            format!("{point}/checksums.json"),
            delete,
            pid.clone(),
        ),
        (
            "edited points.csv",
            "results/points.csv".into(),
            edit,
            "results/points.csv".into(),
        ),
        (
            "truncated points.csv",
            "results/points.csv".into(),
            truncate,
            "results/points.csv".into(),
        ),
        (
            "edited pebble info",
            format!("{pebble}/info.json"),
            edit,
            bid.clone(),
        ),
        (
            "garbled aggregate",
            format!("{pebble}/aggregate.json"),
            garble,
            bid.clone(),
        ),
    ];
    for (what, file, damage, named) in cases {
        damage(&a.join(&file));
        let o = runner::run_sweep(&src, &cfg, &opts(&a), &CrateStages)
            .unwrap_or_else(|e| panic!("{what}: rerun failed: {e}"));
        assert!(
            matches!(o, Outcome::Report(_)),
            "{what}: the rerun must redo it and rebuild the report, got {o:?}"
        );
        assert_eq!(results(&a), want, "{what}: results differ after the redo");
        let log = std::fs::read_to_string(a.join("sweep.log")).expect("log");
        let said = log.lines().rev().take(40).any(|l| {
            l.contains(&named) && (l.contains("do not verify") || l.contains("rebuilding"))
        });
        assert!(said, "{what}: the log does not say that {named} was redone");
        let again = runner::run_sweep(&src, &cfg, &opts(&a), &CrateStages).expect("third run");
        assert!(
            matches!(again, Outcome::NothingToDo { .. }),
            "{what}: {again:?}"
        );
    }

    // --merge verifies too: a damaged point is named, not merged.
    edit(&a.join(format!("{point}/result.json")));
    let e = runner::run_merge(&a, true, None, &CrateStages)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&grid.points[0].id()) && e.contains("do not verify"),
        "{e}"
    );
}

/// Lock files left in a results folder.
fn locks(out: &Path) -> Vec<String> {
    std::fs::read_dir(out)
        .expect("read out")
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".lock-"))
        .collect()
}

#[test]
fn second_run_is_refused_and_a_stale_lock_is_taken_over() {
    let (src, cfg) = smoke();
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("locked");

    // A run holding shard 1/2: the same shard and an unsharded run are refused, naming it.
    let held = Lock::acquire(&out, "1of2").expect("first run's lock");
    for shard in [Shard { k: 1, n: 2 }, Shard::ALL] {
        let mut o = opts(&out);
        o.shard = shard;
        let e = runner::run_sweep(&src, &cfg, &o, &CrateStages)
            .unwrap_err()
            .to_string();
        assert!(e.contains("in use by another sweep"), "{e}");
        assert!(
            e.contains(&format!("1of2 run, pid {}", std::process::id())),
            "{e}"
        );
    }
    assert_eq!(
        locks(&out),
        [".lock-1of2.json"],
        "a refused run leaves no lock"
    );
    drop(held);

    // A lock left by a process that has exited (a crash, a kill -9) is taken over.
    let mut child = std::process::Command::new(std::env::current_exe().expect("exe"))
        .arg("--list")
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let dead_pid = child.id();
    child.wait().expect("wait");
    let dead = Holder {
        pid: dead_pid,
        ..Holder::this_process("all")
    };
    std::fs::write(
        out.join(".lock-all.json"),
        serde_json::to_string(&dead).expect("json"),
    )
    .expect("stale lock");
    let o = runner::run_sweep(&src, &cfg, &opts(&out), &CrateStages).expect("takes over");
    assert!(matches!(o, Outcome::Report(_)), "{o:?}");
    let log = std::fs::read_to_string(out.join("sweep.log")).expect("log");
    assert!(
        log.contains("took over the stale lock") && log.contains(&format!("pid {dead_pid}")),
        "{log}"
    );
    assert!(
        locks(&out).is_empty(),
        "the lock is released on exit: {:?}",
        locks(&out)
    );

    // Released on error too: a run refused for another config leaves no lock behind.
    let mut other = cfg.clone();
    other.master_seed += 1;
    let e = runner::run_sweep(&src, &other, &opts(&out), &CrateStages).unwrap_err();
    assert!(e.to_string().contains("different configuration"), "{e}");
    assert!(locks(&out).is_empty(), "{:?}", locks(&out));
}
