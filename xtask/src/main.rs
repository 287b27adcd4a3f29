//! `cargo xtask`: project automation (the sweep, benchmarks).
fn main() {
    eprintln!("cargo xtask: no subcommands yet");
    std::process::exit(2);
}
