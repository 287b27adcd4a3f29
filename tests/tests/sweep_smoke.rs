//! The end-to-end sweep (issue 7) on the `smoke` preset: every stage of the real pipeline on
//! tiny pebbles. Checks that results, figures and the report are produced, that a finished
//! sweep rerun does nothing, that a sweep killed mid-run resumes without redoing finished
//! points, and that two shards run as two processes and merged equal one unsharded run.

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use xtask::sweep::config::ConfigSource;
use xtask::sweep::grid::{Grid, Shard};
use xtask::sweep::records;
use xtask::sweep::runner::{self, Outcome};
use xtask::sweep::stages::{CollisionMeasure, CrateStages};
use xtask::sweep::store::Store;

mod common;
use common::{opts, smoke};

/// Every point's measurements (deterministic part of the results), by id.
fn measures(out: &Path, grid: &Grid) -> Vec<(String, CollisionMeasure)> {
    let store = Store {
        root: out.to_path_buf(),
    };
    records::load_points(&store, grid)
        .expect("point results load")
        .into_iter()
        .map(|p| (p.id, p.measure))
        .collect()
}

/// Env var that turns [`child_sweep_process`] into a sweep process: `OUT` or `OUT|K/N`.
const CHILD: &str = "PEBBLE_SWEEP_SMOKE_CHILD";

/// Starts this test binary again as a separate process that runs one sweep (the shards and
/// the kill test need real processes; re-running the test binary needs no nested cargo build).
fn spawn_sweep(out: &Path, shard: Option<&str>) -> Child {
    let arg = match shard {
        Some(s) => format!("{}|{s}", out.display()),
        None => out.display().to_string(),
    };
    Command::new(std::env::current_exe().expect("current exe"))
        .args([
            "child_sweep_process",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD, arg)
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("spawn child sweep")
}

/// Not a test on its own: a no-op unless [`CHILD`] is set, then one sweep process.
#[test]
fn child_sweep_process() {
    let Ok(arg) = std::env::var(CHILD) else {
        return;
    };
    let (out, shard) = match arg.split_once('|') {
        Some((o, s)) => (PathBuf::from(o), s.parse::<Shard>().expect("shard")),
        None => (PathBuf::from(arg), Shard::ALL),
    };
    let (src, cfg) = smoke();
    let mut o = opts(&out);
    o.shard = shard;
    o.threads = Some(1);
    runner::run_sweep(&src, &cfg, &o, &CrateStages).expect("child sweep");
}

#[test]
fn smoke_sweep_end_to_end_resume_and_shards() {
    let t0 = Instant::now();
    let (src, cfg) = smoke();
    let grid = Grid::new(&cfg);
    assert!(grid.points.len() >= 2, "smoke grid has a handful of points");
    let tmp = tempfile::tempdir().expect("tempdir");
    let stages = CrateStages;

    // 1. One unsharded run produces results, figures and the report.
    let a = tmp.path().join("a");
    let outcome = runner::run_sweep(&src, &cfg, &opts(&a), &stages).expect("smoke sweep runs");
    let Outcome::Report(summary) = outcome else {
        panic!("first run must build the report, got {outcome:?}");
    };
    assert_eq!(summary.points, grid.points.len());
    for f in [
        "report/index.md",
        "report/fig4_v0_a_over_rp.svg",
        "report/fig5_connections.svg",
        "report/fig6_n_con.svg",
        "report/fig_energy_budget.svg",
        "results/energy_budget.csv",
        "results/points.csv",
        "results/points.json",
        "results/fit-data.csv",
        "results/fit-data.json",
        "results/fits.json",
        "sweep.log",
        "sweep.toml",
        "manifest.json",
    ] {
        assert!(a.join(f).is_file(), "{f} missing");
    }
    // One collision preview strip (collision-sim's strip.png) per material, linked in index.md.
    for m in &cfg.materials {
        let png = std::fs::read(a.join(format!("report/strip_{}.png", m.material.name)))
            .expect("collision preview strip");
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    }
    let index = std::fs::read_to_string(a.join("report/index.md")).expect("index.md");
    for needle in [
        "Fitted constants",
        "| C |",
        "Every point",
        "Comet 67P",
        "monomer-steps",
        "Collision preview",
    ] {
        assert!(index.contains(needle), "index.md lacks {needle:?}");
    }
    for p in &grid.points {
        let dir = a.join("points").join(p.id());
        assert!(
            dir.join("result.json").is_file(),
            "{} has no result",
            p.id()
        );
    }
    // Every point's energy budget closes: its closure error (last column: sum of the parts
    // minus the impact and initial internal energy, over the impact energy, i.e. the ledger's
    // change of its conserved total) is below 1e-2; collision-sim's own test measures 1.5e-4.
    let budget = std::fs::read_to_string(a.join("results/energy_budget.csv")).expect("budget");
    assert_eq!(budget.lines().count(), grid.points.len() + 1, "{budget}");
    for row in budget.lines().skip(1) {
        let closure: f64 = row.rsplit(',').next().unwrap().parse().expect(row);
        assert!(closure.abs() < 1e-2, "energy budget does not close: {row}");
    }
    let first = measures(&a, &grid);
    eprintln!("smoke run: {:.1} s", t0.elapsed().as_secs_f64());

    // 2. A finished sweep rerun does nothing.
    let again = runner::run_sweep(&src, &cfg, &opts(&a), &stages).expect("rerun");
    assert!(
        matches!(again, Outcome::NothingToDo { .. }),
        "rerun did work: {again:?}"
    );

    // 3. Resume after a kill: one point's result gone and a half-written temp folder left,
    //    as a sweep killed while that point was in flight leaves them. Only it is rerun, and it
    //    comes back with the same numbers.
    let victim = grid.points[0].id();
    let keep = a
        .join("points")
        .join(grid.points[1].id())
        .join("result.json");
    let keep_mtime = std::fs::metadata(&keep)
        .and_then(|m| m.modified())
        .expect("mtime");
    std::fs::remove_dir_all(a.join("points").join(&victim)).expect("remove victim");
    let half = a.join("points").join(format!("{victim}.tmp-all"));
    std::fs::create_dir_all(&half).expect("temp folder");
    std::fs::write(half.join("summary.json"), "{ truncated").expect("partial file");
    runner::run_sweep(&src, &cfg, &opts(&a), &stages).expect("resume");
    assert!(!half.exists(), "the killed run's temp folder is cleaned up");
    assert_eq!(
        std::fs::metadata(&keep)
            .and_then(|m| m.modified())
            .expect("mtime"),
        keep_mtime,
        "a finished point was redone"
    );
    assert_eq!(measures(&a, &grid), first, "resumed point differs");

    // 4. Two shards as two processes writing one folder (as on shared storage), then
    //    --merge: the same points as the unsharded run (which ran on 2 threads, the shards on 1).
    let b = tmp.path().join("b");
    let mut kids: Vec<Child> = (1..=2)
        .map(|k| spawn_sweep(&b, Some(&format!("{k}/2"))))
        .collect();
    for kid in &mut kids {
        assert!(kid.wait().expect("wait").success(), "a shard failed");
    }
    assert!(
        !b.join("report/index.md").exists(),
        "shards do not build the report"
    );
    let merged = runner::run_merge(&b, true, Some(2), &stages).expect("merge");
    assert!(matches!(merged, Outcome::Report(_)));
    assert_eq!(
        measures(&b, &grid),
        first,
        "sharded + merged differs from unsharded"
    );
    let fit = |d: &Path| std::fs::read_to_string(d.join("results/fit-data.csv")).expect("fit data");
    assert_eq!(fit(&a), fit(&b));

    // 5. A real kill: start a sweep process, kill it once a point has finished, rerun.
    let c = tmp.path().join("c");
    let mut kid = spawn_sweep(&c, None);
    let deadline = Instant::now() + Duration::from_secs(120);
    let done = |d: &Path| {
        std::fs::read_dir(d.join("points"))
            .map(|it| {
                it.filter_map(Result::ok)
                    .filter(|e| e.path().join("result.json").is_file())
                    .count()
            })
            .unwrap_or(0)
    };
    while done(&c) == 0 && Instant::now() < deadline {
        if kid.try_wait().expect("try_wait").is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = kid.kill();
    let _ = kid.wait();
    let resumed = runner::run_sweep(&src, &cfg, &opts(&c), &stages).expect("resume after kill");
    assert!(
        matches!(resumed, Outcome::Report(_)),
        "resume must finish the sweep: {resumed:?}"
    );
    assert_eq!(measures(&c, &grid), first, "killed + resumed differs");

    eprintln!("sweep_smoke total: {:.1} s", t0.elapsed().as_secs_f64());
}

#[test]
fn bad_inputs_fail_cleanly() {
    let e = ConfigSource::locate("no-such-preset")
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown preset"), "{e}");

    // A folder made by another config is refused, and --force moves it aside.
    let (src, cfg) = smoke();
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("x");
    Store::open(&out, "0000000000000000", "other", false).expect("other sweep's folder");
    let err = runner::run_sweep(&src, &cfg, &opts(&out), &CrateStages).unwrap_err();
    assert!(err.to_string().contains("different configuration"), "{err}");

    // Malformed config: the key and the line are named.
    let bad = tmp.path().join("bad.toml");
    std::fs::write(&bad, src.text.replace("\nmax_steps = ", "\nmax_steps = -")).expect("write");
    let err = ConfigSource::locate(&bad.display().to_string())
        .expect("file exists")
        .parse()
        .unwrap_err()
        .to_string();
    let line = src
        .text
        .lines()
        .position(|l| l.starts_with("max_steps"))
        .expect("max_steps line")
        + 1;
    assert!(
        err.contains("collision.max_steps") && err.contains(&format!(":{line}:")),
        "{err}"
    );
}
