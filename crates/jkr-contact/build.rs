//! Records the git revision of the build (`jkr_contact::GIT_REVISION`), which every crate
//! writes into the provenance of its outputs (aggregate files, collision summaries).
use std::process::Command;

fn main() {
    let rev = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|| "unknown".to_string());
    println!("cargo:rustc-env=PEBBLE_CONTACT_GIT_REV={rev}");
    // HEAD moves on every commit; `refs` catches branch updates. Both are cheap to watch.
    for p in ["../../.git/HEAD", "../../.git/refs/heads"] {
        if std::path::Path::new(p).exists() {
            println!("cargo:rerun-if-changed={p}");
        }
    }
}
