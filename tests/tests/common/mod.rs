//! The smoke preset and the run options the sweep integration tests share.

use std::path::Path;

use xtask::sweep::config::{ConfigSource, SweepConfig};
use xtask::sweep::grid::Shard;
use xtask::sweep::runner::RunOptions;

/// The `smoke` preset, located and parsed.
pub fn smoke() -> (ConfigSource, SweepConfig) {
    let src = ConfigSource::locate("smoke").expect("smoke preset");
    let cfg = src.parse().expect("smoke preset parses");
    (src, cfg)
}

/// A quiet unsharded run on two threads into `out`.
pub fn opts(out: &Path) -> RunOptions {
    RunOptions {
        out: out.to_path_buf(),
        shard: Shard::ALL,
        force: false,
        yes: false,
        threads: Some(2),
        quiet: true,
        prepare_only: false,
    }
}
