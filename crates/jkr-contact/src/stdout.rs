//! The workspace's one stdout writer for the CLIs: a reader that has gone away (`cmd | head -c1`)
//! ends the process quietly with status 0 instead of the panic of `println!` (issue 21 §3). It
//! lives here because every CLI crate depends on jkr-contact.

use std::io::Write;

/// Writes `args` to stdout and flushes. A closed pipe exits the process with status 0 and no
/// message; any other write error exits with status 1 and a message on stderr.
pub fn write_fmt(args: std::fmt::Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.flush()) {
        exit_on(&e);
    }
}

/// Writes `bytes` to stdout and flushes, ending the process as [`write_fmt`] does on error.
pub fn write_bytes(bytes: &[u8]) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(bytes).and_then(|()| out.flush()) {
        exit_on(&e);
    }
}

/// The exit for a failed stdout write: quiet for a closed reader, loud otherwise.
fn exit_on(e: &std::io::Error) -> ! {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(0);
    }
    // stderr may be gone too; nothing more can be reported then.
    let _ = writeln!(std::io::stderr(), "error: cannot write to stdout: {e}");
    std::process::exit(1);
}

/// `print!` through [`write_fmt`]: never panics on a closed stdout.
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => { $crate::stdout::write_fmt(format_args!($($arg)*)) };
}

/// `println!` through [`write_fmt`]: never panics on a closed stdout.
#[macro_export]
macro_rules! outln {
    () => { $crate::stdout::write_fmt(format_args!("\n")) };
    ($($arg:tt)*) => {
        $crate::stdout::write_fmt(format_args!("{}\n", format_args!($($arg)*)))
    };
}
