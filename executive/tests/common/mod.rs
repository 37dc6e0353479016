//! Helpers shared by the command-line tests: run the real `octohil`, make
//! temporary files, parse the one JSON object a command prints.
#![allow(dead_code)] // each test binary uses its own subset

pub mod px4;

use std::path::PathBuf;
use std::process::{Command, Output};

/// `octohil`, started in the test's temporary folder, so the logs that
/// `run` writes by default (under `runs/`) never land in the source tree.
pub fn command() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_octohil"));
    c.current_dir(temp(""));
    c
}

/// Runs `octohil` with `args` and waits for it.
/// `octohil ARGS` started with stdout and stderr piped: the child and the
/// first stderr line `wanted` accepts; the rest of stderr is drained on a
/// thread of its own, so the child never blocks on a full pipe.
pub fn spawn_until(args: &[&str], wanted: impl Fn(&str) -> bool) -> (std::process::Child, String) {
    use std::io::BufRead as _;
    let mut child = command()
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("octohil starts");
    let stderr = child.stderr.take().expect("stderr");
    let mut lines = std::io::BufReader::new(stderr).lines();
    let line = loop {
        let line = lines
            .next()
            .expect("octohil says what it was asked for on stderr")
            .expect("utf-8");
        if wanted(&line) {
            break line;
        }
    };
    std::thread::spawn(move || for _ in lines {});
    (child, line)
}

pub fn octohil(args: &[&str]) -> Output {
    command().args(args).output().expect("octohil starts")
}

/// The CSV trace `sim` writes to `path` with `args` (it must succeed).
pub fn sim_trace(path: &std::path::Path, args: &[&str]) -> Vec<u8> {
    let out = command()
        .arg("sim")
        .args(args)
        .arg("--trace")
        .arg(path)
        .output()
        .expect("octohil starts");
    assert!(
        out.status.success(),
        "sim {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::read(path).expect("sim's trace")
}

/// Counts the calling thread's allocations from now on, having checked
/// that the counter sees allocations at all: a binary that forgot to
/// install the counting allocator would otherwise pass every "allocates
/// nothing" assertion.
pub fn count_this_threads_allocations() {
    use executive::rt::alloc_count::{count, track_this_thread};
    track_this_thread();
    let before = count();
    drop(std::hint::black_box(Vec::<u64>::with_capacity(16)));
    assert!(count() > before, "the counting allocator is not in use");
}

/// A path in this test process's own temporary folder.
pub fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("octohil-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// The single JSON object on stdout.
pub fn json(out: &Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        text.trim_end().lines().count(),
        1,
        "one JSON line: {text}\nstderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&text).expect("stdout is one JSON object")
}

/// Runs `octohil`, asserts it succeeded (showing its stderr if not) and
/// returns its JSON object.
pub fn succeeded(args: &[&str]) -> serde_json::Value {
    let out = octohil(args);
    assert!(
        out.status.success(),
        "octohil {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    json(&out)
}

/// The keys of `report --json` that must equal the run's own JSON.
pub const REPRODUCED: [&str; 6] = [
    "position",
    "attitude",
    "force_variance",
    "torque_variance",
    "timing",
    "misses",
];

/// Asserts that `run` and `report` agree on every key in `keys`.
pub fn assert_same(run: &serde_json::Value, report: &serde_json::Value, keys: &[&str]) {
    for key in keys {
        assert_eq!(run[*key], report[*key], "{key}");
    }
}

/// A board emulator on a new pty, and the path it printed first.
pub struct Board {
    /// The board process.
    pub child: std::process::Child,
    /// The pty path it printed.
    pub path: String,
    /// `serial` or `slcan`.
    pub scheme: &'static str,
    /// Where its stderr went, when a file.
    stderr_file: Option<PathBuf>,
}

impl Board {
    pub fn start(extra: &[&str]) -> Self {
        Self::start_on("serial", extra)
    }

    /// `scheme` is `serial` or `slcan`.
    pub fn start_on(scheme: &'static str, extra: &[&str]) -> Self {
        Self::start_as("controller", scheme, extra)
    }

    /// A board playing `role` (`controller` or `plant`). Its stderr goes
    /// to a file, shown if the test fails (see `Drop`).
    pub fn start_as(role: &str, scheme: &'static str, extra: &[&str]) -> Self {
        use std::sync::atomic::{AtomicU32, Ordering};
        static BOARDS: AtomicU32 = AtomicU32::new(0);
        let n = BOARDS.fetch_add(1, Ordering::Relaxed);
        let path = temp(&format!("board-{role}-{scheme}-{n}.stderr"));
        let file = std::fs::File::create(&path).expect("the board's stderr file");
        let mut board = Self::start_with_stderr(role, scheme, extra, file.into());
        board.stderr_file = Some(path);
        board
    }

    /// A board playing `role`, its stderr to `stderr`.
    pub fn start_with_stderr(
        role: &str,
        scheme: &'static str,
        extra: &[&str],
        stderr: std::process::Stdio,
    ) -> Self {
        let mut child = command()
            .args(["board", "--role", role, "--link", &format!("{scheme}:pty")])
            .args(extra)
            .stdout(std::process::Stdio::piped())
            .stderr(stderr)
            .spawn()
            .expect("octohil board starts");
        let stdout = child.stdout.take().expect("stdout");
        use std::io::BufRead as _;
        let mut first = String::new();
        std::io::BufReader::new(stdout)
            .read_line(&mut first)
            .expect("the board prints its path");
        let path = first.trim().to_string();
        assert!(path.starts_with("/dev/pts/"), "first line: {path:?}");
        Self {
            child,
            path,
            scheme,
            stderr_file: None,
        }
    }

    /// The link to give `run --controller-link`.
    pub fn link(&self) -> String {
        format!("{}:{}", self.scheme, self.path)
    }
}

impl Drop for Board {
    fn drop(&mut self) {
        // Whether the board was still there tells a failed test much.
        let exited = self.child.try_wait().ok().flatten();
        let _ = self.child.kill();
        let _ = self.child.wait();
        if std::thread::panicking() {
            if let Some(path) = &self.stderr_file {
                let said = std::fs::read_to_string(path).unwrap_or_default();
                eprintln!(
                    "the board on {} ({}): exited before the end: {exited:?}; its stderr:\n{said}",
                    self.path, self.scheme
                );
            }
        }
    }
}

/// A new pseudo-terminal: its slave end to give a process as stderr, and a
/// thread that returns everything drawn on it once the last holder of the
/// slave has exited.
pub fn terminal() -> (std::process::Stdio, std::thread::JoinHandle<String>) {
    use std::io::Read as _;
    let pty = nix::pty::openpty(None, None).expect("a pseudo-terminal");
    let slave = std::process::Stdio::from(std::fs::File::from(pty.slave));
    let mut master = std::fs::File::from(pty.master);
    let reader = std::thread::spawn(move || {
        let (mut seen, mut buf) = (Vec::new(), [0u8; 4096]);
        // Ends with EIO once the slave's last holder exits.
        while let Ok(n) = master.read(&mut buf) {
            if n == 0 {
                break;
            }
            seen.extend_from_slice(&buf[..n]);
        }
        String::from_utf8_lossy(&seen).into_owned()
    });
    (slave, reader)
}

/// `run --afap --duration DURATION --json EXTRA`: the run most tests read
/// the JSON of.
fn afap_args<'a>(duration: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["run", "--afap", "--duration", duration, "--json"];
    args.extend_from_slice(extra);
    args
}

/// `octohil run --afap --duration DURATION --json EXTRA`, waited for.
pub fn afap(duration: &str, extra: &[&str]) -> Output {
    octohil(&afap_args(duration, extra))
}

/// [`afap`], which must succeed: its JSON.
pub fn afap_json(duration: &str, extra: &[&str]) -> serde_json::Value {
    succeeded(&afap_args(duration, extra))
}

/// A 1-s `run --afap --json` with a board on `flag` (`--controller-link`
/// or `--plant-link`) at `link`, and `extra`: its JSON, having succeeded.
pub fn afap_second_with(flag: &str, link: &str, extra: &[&str]) -> serde_json::Value {
    afap_json("1", &[&[flag, link], extra].concat())
}
