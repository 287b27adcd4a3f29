//! A single-node Slurm on localhost for the check: munged, slurmctld and slurmd from Debian's
//! `slurm-wlm`, configured in a work folder (no cgroups, proctrack/linuxproc, task/none) and
//! torn down when dropped (also on failure).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use super::log::{log, CheckError};

/// The running daemons and the environment that points Slurm's commands at them.
pub(crate) struct Cluster {
    /// Work folder holding the config, state, spool, logs and the munge key and socket.
    pub(crate) dir: PathBuf,
    /// `SLURM_CONF` for every Slurm command.
    pub(crate) conf: PathBuf,
    /// CPUs of the node (from `slurmd -C`).
    pub(crate) cpus: usize,
    children: Vec<(&'static str, Child)>,
}

/// Runs `cmd` and returns its stdout, or an error naming the command and its stderr.
pub(crate) fn output(cmd: &mut Command) -> Result<String, CheckError> {
    let what = format!("{cmd:?}");
    let o = cmd
        .output()
        .map_err(|e| CheckError::Step(format!("{what}: {e}")))?;
    if !o.status.success() {
        return Err(CheckError::Step(format!(
            "{what} failed ({}): {}",
            o.status,
            String::from_utf8_lossy(&o.stderr).trim()
        )));
    }
    Ok(String::from_utf8_lossy(&o.stdout).into_owned())
}

/// Installs `slurm-wlm` with apt-get when `slurmctld` is missing (root only).
pub(crate) fn ensure_installed(allow_install: bool) -> Result<(), CheckError> {
    if which("slurmctld") && which("slurmd") && which("munged") && which("sbatch") {
        log("slurm-wlm is installed");
        return Ok(());
    }
    if !allow_install {
        return Err(CheckError::Step(
            "slurmctld/slurmd/munged/sbatch not found and --no-install given: \
             apt-get install slurm-wlm"
                .into(),
        ));
    }
    let uid = output(Command::new("id").arg("-u"))?;
    if uid.trim() != "0" {
        return Err(CheckError::Step(format!(
            "slurm-wlm is missing and installing it needs root (uid is {})",
            uid.trim()
        )));
    }
    let t = Instant::now();
    log("installing slurm-wlm: apt-get install -y --no-install-recommends slurm-wlm");
    let install = || {
        Command::new("apt-get")
            .args(["install", "-y", "--no-install-recommends", "slurm-wlm"])
            .env("DEBIAN_FRONTEND", "noninteractive")
            .stdout(Stdio::null())
            .status()
    };
    let ok = install().map(|s| s.success()).unwrap_or(false);
    if !ok {
        // A fresh machine may have no package lists yet.
        log("apt-get install failed; running apt-get update and retrying");
        output(Command::new("apt-get").arg("update"))?;
        if !install().map(|s| s.success()).unwrap_or(false) {
            return Err(CheckError::Step("apt-get install slurm-wlm failed".into()));
        }
    }
    log(&format!(
        "installed slurm-wlm in {:.1} s",
        t.elapsed().as_secs_f64()
    ));
    Ok(())
}

fn which(bin: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|p| {
        std::env::split_paths(&p)
            .chain([PathBuf::from("/usr/sbin"), PathBuf::from("/sbin")])
            .any(|d| d.join(bin).is_file())
    })
}

/// A TCP port that is free now (bound to port 0 and released).
fn free_port() -> Result<u16, CheckError> {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .map_err(|e| CheckError::Step(format!("no free TCP port: {e}")))
}

fn write(path: &Path, text: &[u8]) -> Result<(), CheckError> {
    std::fs::write(path, text)
        .map_err(|e| CheckError::Step(format!("writing {}: {e}", path.display())))
}

/// The node line of `slurmd -C` as `NodeName=localhost ...` (CPUs, boards, sockets, cores,
/// threads, RealMemory), and its CPU count.
fn node_line() -> Result<(String, usize), CheckError> {
    let c = output(Command::new("slurmd").arg("-C"))?;
    let first = c.lines().next().unwrap_or("");
    let fields: Vec<&str> = first
        .split_whitespace()
        .filter(|f| !f.starts_with("NodeName="))
        .collect();
    let cpus = fields
        .iter()
        .find_map(|f| f.strip_prefix("CPUs="))
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| CheckError::Step(format!("no CPUs= in `slurmd -C`: {first}")))?;
    Ok((
        format!(
            "NodeName=localhost NodeAddr=127.0.0.1 {} State=UNKNOWN",
            fields.join(" ")
        ),
        cpus,
    ))
}

impl Cluster {
    /// Writes the config into `dir` (emptied first) and starts munged, slurmctld and slurmd;
    /// returns once the node is idle.
    pub(crate) fn start(dir: &Path, timeout: Duration) -> Result<Self, CheckError> {
        let _ = std::fs::remove_dir_all(dir);
        for sub in ["state", "spool", "munge"] {
            std::fs::create_dir_all(dir.join(sub))
                .map_err(|e| CheckError::Step(format!("creating {}: {e}", dir.display())))?;
        }
        let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
        let d = dir.display().to_string();
        // munged wants a private key (0600) and a socket folder others can traverse.
        let key = dir.join("munge/munge.key");
        let bytes: Vec<u8> = (0..32).flat_map(|_| rand::random::<[u8; 32]>()).collect();
        write(&key, &bytes)?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o600));
            let _ =
                std::fs::set_permissions(dir.join("munge"), std::fs::Permissions::from_mode(0o755));
        }
        let (node, cpus) = node_line()?;
        let (ctld_port, d_port) = (free_port()?, free_port()?);
        let conf = dir.join("slurm.conf");
        let text = format!(
            "# Written by `cargo xtask slurm-check`: one node on localhost, no cgroups.\n\
             ClusterName=pebblecheck\nSlurmctldHost=localhost(127.0.0.1)\n\
             SlurmUser=root\nSlurmdUser=root\n\
             AuthType=auth/munge\nAuthInfo=socket={d}/munge/munged.socket\n\
             SlurmctldPort={ctld_port}\nSlurmdPort={d_port}\n\
             StateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/slurmctld.log\nSlurmdLogFile={d}/slurmd.log\n\
             ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\n\
             JobCompType=jobcomp/filetxt\nJobCompLoc={d}/jobcomp.log\n\
             SchedulerType=sched/backfill\nSelectType=select/cons_tres\n\
             SelectTypeParameters=CR_Core\nDefMemPerCPU=512\nReturnToService=2\n\
             MinJobAge=3600\nMpiDefault=none\n\
             {node}\n\
             PartitionName=check Nodes=localhost Default=YES MaxTime=INFINITE State=UP\n"
        );
        write(&conf, text.as_bytes())?;
        write(
            &dir.join("cgroup.conf"),
            b"CgroupAutomount=no\nConstrainCores=no\nConstrainRAMSpace=no\n",
        )?;
        let mut c = Cluster {
            dir: dir.clone(),
            conf,
            cpus,
            children: Vec::new(),
        };
        c.spawn(
            "munged",
            Command::new("munged").args([
                "-F".to_string(),
                "--force".into(),
                format!("--socket={d}/munge/munged.socket"),
                format!("--key-file={}", key.display()),
                format!("--pid-file={d}/munge/munged.pid"),
                format!("--log-file={d}/munge/munged.log"),
                format!("--seed-file={d}/munge/munged.seed"),
            ]),
        )?;
        c.wait_for(timeout, "munged socket", || {
            dir.join("munge/munged.socket").exists()
        })?;
        c.spawn("slurmctld", Command::new("slurmctld").args(["-D", "-i"]))?;
        c.spawn(
            "slurmd",
            Command::new("slurmd").args(["-D", "-N", "localhost"]),
        )?;
        c.wait_idle(timeout)?;
        log(&format!(
            "slurm is up in {d}: slurmctld port {ctld_port}, slurmd port {d_port}, \
             node `{node}`"
        ));
        Ok(c)
    }

    fn spawn(&mut self, name: &'static str, cmd: &mut Command) -> Result<(), CheckError> {
        let out = self.dir.join(format!("{name}.out"));
        let f = std::fs::File::create(&out)
            .map_err(|e| CheckError::Step(format!("creating {}: {e}", out.display())))?;
        let err = f
            .try_clone()
            .map_err(|e| CheckError::Step(format!("{}: {e}", out.display())))?;
        let child = cmd
            .env("SLURM_CONF", &self.conf)
            .stdin(Stdio::null())
            .stdout(f)
            .stderr(err)
            .spawn()
            .map_err(|e| CheckError::Step(format!("starting {name}: {e}")))?;
        log(&format!("started {name} (pid {})", child.id()));
        self.children.push((name, child));
        Ok(())
    }

    /// Polls `ok` every 0.2 s; fails after `timeout` or when a daemon has exited, showing the
    /// tail of its output.
    fn wait_for(
        &mut self,
        timeout: Duration,
        what: &str,
        mut ok: impl FnMut() -> bool,
    ) -> Result<(), CheckError> {
        let t = Instant::now();
        while !ok() {
            for (name, child) in &mut self.children {
                if let Ok(Some(status)) = child.try_wait() {
                    let tail = std::fs::read_to_string(self.dir.join(format!("{name}.out")))
                        .unwrap_or_default();
                    let tail: Vec<&str> = tail.lines().rev().take(8).collect();
                    return Err(CheckError::Step(format!(
                        "{name} exited ({status}) while waiting for {what}; its last lines:\n{}",
                        tail.into_iter().rev().collect::<Vec<_>>().join("\n")
                    )));
                }
            }
            if t.elapsed() > timeout {
                return Err(CheckError::Step(format!(
                    "timed out after {:.0} s waiting for {what}",
                    timeout.as_secs_f64()
                )));
            }
            std::thread::sleep(Duration::from_millis(200));
        }
        Ok(())
    }

    /// Waits until the node is idle (up, and no job on it, also none completing).
    pub(crate) fn wait_idle(&mut self, timeout: Duration) -> Result<(), CheckError> {
        let conf = self.conf.clone();
        self.wait_for(timeout, "node localhost idle", || {
            Command::new("sinfo")
                .args(["-h", "-n", "localhost", "-o", "%T"])
                .env("SLURM_CONF", &conf)
                .output()
                .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
        })
    }

    /// A Slurm command with `SLURM_CONF` set.
    pub(crate) fn cmd(&self, bin: &str) -> Command {
        let mut c = Command::new(bin);
        c.env("SLURM_CONF", &self.conf);
        c
    }
}

impl Drop for Cluster {
    /// Cancels every job, waits up to 10 s for them to end, then stops the daemons (TERM, then
    /// KILL after 5 s) in reverse start order.
    fn drop(&mut self) {
        let _ = self.cmd("scancel").args(["--user", "root"]).status();
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(10) {
            let busy = self
                .cmd("squeue")
                .args(["-h", "-t", "RUNNING,COMPLETING"])
                .output()
                .map(|o| !String::from_utf8_lossy(&o.stdout).trim().is_empty())
                .unwrap_or(false);
            if !busy {
                break;
            }
            std::thread::sleep(Duration::from_millis(300));
        }
        while let Some((name, mut child)) = self.children.pop() {
            let pid = child.id().to_string();
            let _ = Command::new("kill").args(["-TERM", &pid]).status();
            let t = Instant::now();
            while t.elapsed() < Duration::from_secs(5) {
                if let Ok(Some(_)) = child.try_wait() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(100));
            }
            if let Ok(None) = child.try_wait() {
                let _ = child.kill();
                let _ = child.wait();
            }
            log(&format!("stopped {name} (pid {pid})"));
        }
    }
}
