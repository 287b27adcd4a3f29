//! Watching the check's jobs: `squeue` lines (one per array task), the final job records from
//! the `jobcomp/filetxt` log (what `sacct` shows where accounting runs), and polling with a
//! timeout.

use std::time::{Duration, Instant};

use super::cluster::{output, Cluster};
use super::log::{log, CheckError};

/// One task as `squeue -r` lists it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Task {
    /// `JOB` or `JOB_TASK`.
    pub(crate) id: String,
    /// PENDING, RUNNING, COMPLETING, ...
    pub(crate) state: String,
    /// Why it waits (`Dependency`, `DependencyNeverSatisfied`, `None`, ...).
    pub(crate) reason: String,
}

/// The queued tasks of `jobs` (array tasks one per line).
pub(crate) fn tasks(c: &Cluster, jobs: &[&str]) -> Result<Vec<Task>, CheckError> {
    let out =
        output(
            c.cmd("squeue")
                .args(["-h", "-r", "-o", "%i|%T|%r|%j", "-j", &jobs.join(",")]),
        )
        .or_else(|e| {
            // squeue fails on a job list none of which is known any more: nothing queued.
            if e.to_string().contains("Invalid job id") {
                Ok(String::new())
            } else {
                Err(e)
            }
        })?;
    Ok(out
        .lines()
        .filter_map(|l| {
            let mut f = l.split('|');
            Some(Task {
                id: f.next()?.trim().to_string(),
                state: f.next()?.trim().to_string(),
                reason: f.next()?.trim().to_string(),
            })
        })
        .collect())
}

/// Polls `squeue` every 0.2 s, logging each change of the queue, until `done` holds for the
/// current tasks; fails after `timeout`.
pub(crate) fn wait_until(
    c: &Cluster,
    jobs: &[&str],
    timeout: Duration,
    what: &str,
    mut done: impl FnMut(&[Task]) -> bool,
) -> Result<Vec<Task>, CheckError> {
    let t = Instant::now();
    let mut last: Option<Vec<Task>> = None;
    loop {
        let now = tasks(c, jobs)?;
        if last.as_ref() != Some(&now) {
            let lines: Vec<String> = now
                .iter()
                .map(|t| format!("{} {} ({})", t.id, t.state, t.reason))
                .collect();
            log(&format!(
                "squeue: {}",
                if lines.is_empty() {
                    "empty".to_string()
                } else {
                    lines.join(", ")
                }
            ));
            last = Some(now.clone());
        }
        if done(&now) {
            return Ok(now);
        }
        if t.elapsed() > timeout {
            return Err(CheckError::Step(format!(
                "timed out after {:.0} s waiting for {what}",
                timeout.as_secs_f64()
            )));
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// The finished-job records (`JobId=.. JobState=.. ArrayJobId=.. ArrayTaskId=..`) of the
/// `jobcomp/filetxt` log, shortened to the fields that matter, one line each.
pub(crate) fn finished(c: &Cluster) -> Vec<String> {
    let text = std::fs::read_to_string(c.dir.join("jobcomp.log")).unwrap_or_default();
    text.lines()
        .map(|l| {
            l.split_whitespace()
                .filter(|f| {
                    [
                        "JobId=",
                        "Name=",
                        "JobState=",
                        "ArrayJobId=",
                        "ArrayTaskId=",
                        "ExitCode=",
                        "StartTime=",
                        "EndTime=",
                    ]
                    .iter()
                    .any(|k| f.starts_with(k))
                })
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect()
}

/// The final state of array task `task` of job `array` (or of job `array` when `task` is
/// `None`) from the last matching jobcomp record.
pub(crate) fn final_state(c: &Cluster, array: &str, task: Option<u32>) -> Option<String> {
    let field = |l: &str, k: &str| {
        l.split_whitespace()
            .find_map(|f| f.strip_prefix(k).map(str::to_string))
    };
    finished(c)
        .iter()
        .rev()
        .filter(|l| match task {
            Some(t) => {
                field(l, "ArrayJobId=").as_deref() == Some(array)
                    && field(l, "ArrayTaskId=") == Some(t.to_string())
            }
            None => field(l, "JobId=").as_deref() == Some(array),
        })
        .find_map(|l| field(l, "JobState="))
}
