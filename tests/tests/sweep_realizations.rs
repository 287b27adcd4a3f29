//! Issue 18 §2: a smoke-size sweep with `pebbles.realizations = 2` runs end to end; every grid
//! point runs on both realizations' pebbles, the tables carry the realization and the scatter
//! between runs, and the report gives every fitted constant as value [low, high].

use xtask::sweep::config::ConfigSource;
use xtask::sweep::grid::Grid;
use xtask::sweep::runner::{self, Outcome};
use xtask::sweep::stages::CrateStages;

mod common;
use common::{opts, smoke};

#[test]
fn two_realizations_run_end_to_end_with_intervals() {
    let (src, one) = smoke();
    let text = src
        .text
        .replace("[pebbles]\n", "[pebbles]\nrealizations = 2\n");
    let src = ConfigSource {
        origin: "smoke with realizations = 2".into(),
        text,
        base_dir: src.base_dir,
    };
    let cfg = src.parse().expect("parses");
    assert_eq!(cfg.pebbles.realizations, 2);
    assert_ne!(cfg.numbers_hash(), one.numbers_hash());
    let grid = Grid::new(&cfg);
    // Twice the points of the one-realization grid, realization 0 with the old ids.
    let one_ids: Vec<String> = Grid::new(&one).points.iter().map(|p| p.id()).collect();
    assert_eq!(grid.points.len(), 2 * one_ids.len());
    for id in &one_ids {
        assert!(grid.points.iter().any(|p| &p.id() == id), "{id} kept");
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("k2");
    let outcome = runner::run_sweep(&src, &cfg, &opts(&out), &CrateStages).expect("sweep runs");
    let Outcome::Report(summary) = outcome else {
        panic!("must build the report, got {outcome:?}");
    };
    assert_eq!(summary.points, grid.points.len());
    for unit in [
        "ice_bcca256",
        "ice_bcca256_r1",
        "ice_phi0.2_fid",
        "ice_phi0.2_fid_r1",
    ] {
        assert!(out.join("pebbles").join(unit).is_dir(), "{unit} missing");
    }
    // The two BCCA cells are independent draws: their seeds differ.
    let seed = |u: &str| -> serde_json::Value {
        let t = std::fs::read_to_string(out.join("pebbles").join(u).join("info.json")).unwrap();
        serde_json::from_str::<serde_json::Value>(&t).unwrap()["seed"].clone()
    };
    assert_ne!(seed("ice_bcca256"), seed("ice_bcca256_r1"));

    let points_csv = std::fs::read_to_string(out.join("results/points.csv")).unwrap();
    assert!(points_csv.lines().next().unwrap().contains("realization"));
    // Every grid point has two runs, so the scatter between runs is a number.
    let stats = std::fs::read_to_string(out.join("results/point-stats.csv")).unwrap();
    let rows: Vec<&str> = stats.lines().skip(1).collect();
    assert_eq!(rows.len(), one_ids.len());
    for r in rows {
        let f: Vec<&str> = r.split(',').collect();
        assert_eq!(f[4], "2", "{r}");
        assert!(f[6].parse::<f64>().is_ok_and(|s| s >= 0.0), "std in {r}");
        assert!(
            f[7].parse::<f64>().is_ok_and(|s| s > 0.0),
            "MC error in {r}"
        );
    }

    // fits.json: each fitted constant with its interval, resampled by pebble; the best fit and
    // the median lie inside (the percentile interval of a bootstrap whose replicates include
    // the original sample; with two pebbles half the replicates are that sample).
    let fits: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results/fits.json")).unwrap())
            .unwrap();
    for k in ["C", "C_con", "C_2"] {
        let f = &fits[k];
        let g = |key: &str| f[key].as_f64().unwrap_or(f64::NAN);
        assert!(
            g("ci95_low") <= g("best") && g("best") <= g("ci95_high"),
            "{k}: {f}"
        );
        assert!(g("ci95_low") <= g("bootstrap_median") && g("bootstrap_median") <= g("ci95_high"));
        assert_eq!(f["bootstrap"]["resample"], "pebbles", "{k}");
        assert_eq!(f["n_used"], 4, "{k}");
    }
    let index = std::fs::read_to_string(out.join("report/index.md")).unwrap();
    for needle in [
        "this sweep [95% interval]",
        "resampling 2 pebbles",
        "Scatter between runs",
        "| realization |",
    ] {
        assert!(index.contains(needle), "index.md lacks {needle:?}");
    }
    let c = &fits["C"];
    let shown = format!(
        "{:.3} [{:.3}, {:.3}]",
        c["best"].as_f64().unwrap(),
        c["ci95_low"].as_f64().unwrap(),
        c["ci95_high"].as_f64().unwrap()
    );
    assert!(index.contains(&shown), "index.md lacks {shown}");
}
