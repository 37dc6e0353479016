//! Starting, watching and (on request) restarting a role's process.
//!
//! Owns one thread per role that spawns the child and then blocks in
//! `wait()` on it for the whole run. The thread that forks a child must live
//! as long as the child may: PR_SET_PDEATHSIG, which the child requests,
//! fires when that thread exits. What the thread learns (ready, exited,
//! respawned, the pid) it publishes through atomics that the cycle thread
//! reads without locking or blocking. A role says `ready` on the first
//! line of its stdout, or `error: <why>` when it cannot start (a board
//! that refused the handshake, say): the reason becomes the run's error.

use std::io::{BufRead as _, BufReader, Write as _};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context as _};

/// What the cycle thread may know of a role, lock-free.
#[derive(Debug, Default)]
pub struct RoleStatus {
    /// The current process is up and has said it is ready.
    pub alive: AtomicBool,
    /// Incremented each time a process becomes ready (1 for the first).
    pub generation: AtomicU32,
    /// How many processes of this role have exited.
    pub exits: AtomicU32,
    /// The current (or last) pid.
    pub pid: AtomicU32,
    /// Every pid this role has had, in order.
    pub pids: Mutex<Vec<u32>>,
    /// The reason the supervisor gave up, if it did.
    pub failure: Mutex<Option<String>>,
}

/// How to start a role.
#[derive(Clone, Debug)]
pub struct SpawnSpec {
    /// `plant` or `controller`: the subcommand and the name in `ps`.
    pub role: &'static str,
    /// Arguments after the subcommand.
    pub args: Vec<String>,
    /// Extra arguments for the first process only (an injected fault).
    pub first_only_args: Vec<String>,
    /// The resolved configuration, written to the child's stdin.
    pub config_json: String,
    /// Start a new process when one exits.
    pub respawn: bool,
    /// Processes this role may have in all (the first and its restarts);
    /// each is told its number with `--generation N`, from 1.
    pub max_generations: u32,
    /// How long a process may take to say it is ready.
    pub startup_timeout: Duration,
}

/// A role's supervising thread.
pub struct Supervisor {
    /// What the cycle thread reads.
    pub status: Arc<RoleStatus>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// What a starting role says on the first line of its stdout: `ready`, or
/// `error: ` and why it could not start (`role::say_not_ready`).
#[derive(Clone, Debug, PartialEq, Eq)]
enum Said {
    /// `ready`.
    Ready,
    /// `error: <why>`.
    Failed(String),
    /// Nothing, or a line that is neither.
    Nothing,
}

impl Said {
    fn of(line: &str) -> Self {
        let line = line.trim();
        if line == "ready" {
            return Self::Ready;
        }
        match line.strip_prefix("error: ") {
            Some(why) if !why.trim().is_empty() => Self::Failed(why.trim().to_string()),
            _ => Self::Nothing,
        }
    }
}

fn spawn_ready(spec: &SpawnSpec, first: bool, generation: u32) -> anyhow::Result<Child> {
    let exe = std::env::current_exe().context("locating the octohil binary")?;
    let mut command = Command::new(exe);
    command
        .arg(spec.role)
        .args(&spec.args)
        .args(["--generation", &generation.to_string()]);
    if first {
        command.args(&spec.first_only_args);
    }
    // Its own process group: a Ctrl-C at the terminal reaches the executive
    // only, which then stops the roles in order.
    use std::os::unix::process::CommandExt as _;
    command
        .process_group(0)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit());
    let mut child = command
        .spawn()
        .with_context(|| format!("starting the {} process", spec.role))?;
    if let Some(mut stdin) = child.stdin.take() {
        stdin
            .write_all(spec.config_json.as_bytes())
            .with_context(|| format!("sending the configuration to the {}", spec.role))?;
    }
    let stdout = child
        .stdout
        .take()
        .ok_or_else(|| anyhow!("no stdout from the {}", spec.role))?;
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let said = match BufReader::new(stdout).read_line(&mut line) {
            Ok(_) => Said::of(&line),
            Err(_) => Said::Nothing,
        };
        let _ = tx.send(said);
    });
    match rx.recv_timeout(spec.startup_timeout) {
        Ok(Said::Ready) => Ok(child),
        Ok(said) => {
            let status = child.wait().ok();
            let exit = status.map_or_else(|| "unknown".to_string(), |s| s.to_string());
            match said {
                Said::Failed(why) => {
                    bail!("the {} process could not start: {why} ({exit})", spec.role)
                }
                _ => bail!(
                    "the {} process exited before it was ready, without saying why ({exit})",
                    spec.role
                ),
            }
        }
        Err(_) => {
            let _ = child.kill();
            let _ = child.wait();
            bail!(
                "the {} process was not ready within {:?}",
                spec.role,
                spec.startup_timeout
            )
        }
    }
}

impl Supervisor {
    /// Starts the role's thread and waits until its first process is ready.
    pub fn start(spec: SpawnSpec) -> anyhow::Result<Self> {
        let status = Arc::new(RoleStatus::default());
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<(), String>>();
        let thread = {
            let status = Arc::clone(&status);
            let stop = Arc::clone(&stop);
            std::thread::Builder::new()
                .name(format!("supervise-{}", spec.role))
                .spawn(move || supervise(&spec, &status, &stop, &ready_tx))
                .context("starting a supervisor thread")?
        };
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(Self {
                status,
                stop,
                thread: Some(thread),
            }),
            Ok(Err(e)) => {
                let _ = thread.join();
                Err(anyhow!(e))
            }
            Err(_) => Err(anyhow!(
                "the supervisor thread ended before its process was ready"
            )),
        }
    }

    /// No more respawns: the run is ending, and a process that ends now
    /// (the controller, told by the plant's last state) has done its work.
    pub fn stop_respawning(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    /// Stops the role: no more respawns, SIGTERM, SIGKILL after `grace`.
    pub fn shutdown(mut self, grace: Duration) {
        self.stop.store(true, Ordering::SeqCst);
        let pid = self.status.pid.load(Ordering::SeqCst);
        let signal = |sig| {
            if let Ok(p) = i32::try_from(pid) {
                let _ = nix::sys::signal::kill(nix::unistd::Pid::from_raw(p), sig);
            }
        };
        if self.status.alive.load(Ordering::SeqCst) {
            signal(nix::sys::signal::Signal::SIGTERM);
            let deadline = Instant::now() + grace;
            while self.status.alive.load(Ordering::SeqCst) && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(2));
            }
            if self.status.alive.load(Ordering::SeqCst) {
                signal(nix::sys::signal::Signal::SIGKILL);
            }
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn supervise(
    spec: &SpawnSpec,
    status: &RoleStatus,
    stop: &AtomicBool,
    ready: &std::sync::mpsc::Sender<Result<(), String>>,
) {
    let mut first = true;
    let mut generation = 1;
    loop {
        let mut child = match spawn_ready(spec, first, generation) {
            Ok(c) => c,
            Err(e) => {
                let message = format!("{e:#}");
                if first {
                    let _ = ready.send(Err(message));
                } else if let Ok(mut f) = status.failure.lock() {
                    *f = Some(message);
                }
                return;
            }
        };
        status.pid.store(child.id(), Ordering::SeqCst);
        if let Ok(mut pids) = status.pids.lock() {
            pids.push(child.id());
        }
        // Stopped while this one was starting: `shutdown` saw no live
        // process to signal, so end it here rather than wait on it forever.
        if !first && stop.load(Ordering::SeqCst) {
            let _ = child.kill();
            let _ = child.wait();
            return;
        }
        status.alive.store(true, Ordering::SeqCst);
        status.generation.fetch_add(1, Ordering::SeqCst);
        if first {
            let _ = ready.send(Ok(()));
            first = false;
        }
        let exit = child.wait();
        status.alive.store(false, Ordering::SeqCst);
        status.exits.fetch_add(1, Ordering::SeqCst);
        if stop.load(Ordering::SeqCst) || !spec.respawn {
            return;
        }
        generation += 1;
        if generation > spec.max_generations {
            if let Ok(mut f) = status.failure.lock() {
                *f = Some(format!(
                    "the {} ended {} times; no more restarts",
                    spec.role, spec.max_generations
                ));
            }
            eprintln!(
                "octohil: the {} ended {} times; no more restarts",
                spec.role, spec.max_generations
            );
            return;
        }
        eprintln!(
            "octohil: the {} process (pid {}) ended ({exit:?}); starting a new one",
            spec.role,
            child.id()
        );
        // The dead process's publisher and subscriber are still registered
        // with the services; remove them before its successor opens its own.
        if let Err(e) = io::ipc::clean_dead_nodes() {
            eprintln!("octohil: cleaning the dead {}'s resources: {e}", spec.role);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Said;

    #[test]
    fn the_first_line_says_ready_or_why_not() {
        assert_eq!(Said::of("ready\n"), Said::Ready);
        assert_eq!(
            Said::of("error: the board on /dev/pts/3 refuses the rate 500 Hz\n"),
            Said::Failed("the board on /dev/pts/3 refuses the rate 500 Hz".to_string())
        );
        assert_eq!(Said::of(""), Said::Nothing);
        assert_eq!(Said::of("error: \n"), Said::Nothing);
        assert_eq!(Said::of("hello\n"), Said::Nothing);
    }
}
