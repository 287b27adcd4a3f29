//! Progress: one overall bar with an ETA plus per-point lines on a terminal; plain timestamped
//! lines when stderr is not a terminal (indicatif hides itself there, and batch logs need
//! lines); every line also goes to `sweep.log` in the results folder.

use std::fs::{File, OpenOptions};
use std::io::{IsTerminal, Write};
use std::path::Path;
use std::sync::Mutex;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The sweep's log and progress display.
#[derive(Debug)]
pub struct Progress {
    bar: Option<ProgressBar>,
    file: Option<Mutex<File>>,
    start: Instant,
    quiet: bool,
}

impl Progress {
    /// Logs to `log_path` (appending) and to stderr.
    pub fn new(log_path: Option<&Path>, quiet: bool) -> std::io::Result<Self> {
        let file = match log_path {
            Some(p) => Some(Mutex::new(
                OpenOptions::new().create(true).append(true).open(p)?,
            )),
            None => None,
        };
        Ok(Self {
            bar: None,
            file,
            start: Instant::now(),
            quiet,
        })
    }

    /// Starts the overall bar over `total` units (only on a terminal).
    pub fn start_bar(&mut self, total: u64, what: &str) {
        if self.quiet || !std::io::stderr().is_terminal() || total == 0 {
            return;
        }
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} (ETA {eta_precise})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_prefix(what.to_string());
        self.bar = Some(bar);
    }

    /// One unit done.
    pub fn inc(&self) {
        if let Some(b) = &self.bar {
            b.inc(1);
        }
    }

    /// Removes the bar.
    pub fn finish_bar(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }

    /// A log line: stderr (above the bar) and the log file.
    pub fn line(&self, msg: &str) {
        let elapsed = self.start.elapsed().as_secs_f64();
        let text = format!("[{:>8.1}s] {msg}", elapsed);
        if !self.quiet {
            match &self.bar {
                Some(b) => b.println(&text),
                None => eprintln!("{text}"),
            }
        }
        if let Some(f) = &self.file {
            let unix = SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0);
            if let Ok(mut f) = f.lock() {
                // A failed log write must not stop the sweep; the line is on stderr anyway.
                let _ = writeln!(f, "{unix} {text}");
            }
        }
    }

    /// Seconds since start.
    pub fn elapsed_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}
