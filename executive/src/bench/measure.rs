//! Running what the bench measures: a process with its output captured
//! and a time limit, the CPU and priority every real-time measurement
//! takes, and the error of a measurement that gave no figures. Shared by
//! every measurement of [`super`].

use std::io::Read as _;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// How to install cyclictest where it is missing.
pub const INSTALL_HINT: &str = "apt-get install rt-tests";

/// SCHED_FIFO priority of every real-time measurement: the executive's
/// default.
pub const PRIORITY: u8 = 80;

/// The CPU of every real-time measurement: the last, as the executive's.
#[must_use]
pub fn cpu() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZero::get) - 1
}

/// A measurement that gave no figures.
#[derive(Debug, thiserror::Error)]
pub enum MeasureError {
    /// A process would not start.
    #[error("cannot start {what}: {source}")]
    Spawn {
        /// The command.
        what: String,
        /// Why.
        source: std::io::Error,
    },
    /// A process ran too long and was killed.
    #[error("{what} did not finish within {seconds:.0} s and was killed")]
    Timeout {
        /// The command.
        what: String,
        /// The limit [s].
        seconds: f64,
    },
    /// A process said something unexpected, or nothing.
    #[error("{what}: {detail}")]
    Output {
        /// The command or measurement.
        what: String,
        /// What was wrong.
        detail: String,
    },
    /// cyclictest is missing and could not be installed.
    #[error("cyclictest is not on PATH; install it (Debian and Ubuntu: `{}`, as root) and run the bench again", INSTALL_HINT)]
    NoCyclictest,
    /// iceoryx2 refused.
    #[error(transparent)]
    Ipc(#[from] io::ipc::IpcError),
    /// The logger failed.
    #[error(transparent)]
    Log(#[from] logs::LogError),
    /// The scenario of the logger's records.
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
}

/// Runs `cmd` with its output captured, killing it after `timeout`.
pub(crate) fn output_within(
    cmd: &mut Command,
    what: &str,
    timeout: Duration,
) -> Result<Output, MeasureError> {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|source| MeasureError::Spawn {
            what: what.to_string(),
            source,
        })?;
    // Read both pipes while waiting, so a full pipe never stalls the child.
    let drain = |pipe: Option<Box<dyn std::io::Read + Send>>| {
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            if let Some(mut p) = pipe {
                let _ = p.read_to_end(&mut buf);
            }
            buf
        })
    };
    let out = drain(child.stdout.take().map(|p| Box::new(p) as _));
    let err = drain(child.stderr.take().map(|p| Box::new(p) as _));
    // No deadline where it would overflow the clock (an absurd --seconds).
    let deadline = Instant::now().checked_add(timeout);
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) if deadline.is_none_or(|d| Instant::now() < d) => {
                std::thread::sleep(Duration::from_millis(10));
            }
            Ok(None) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(MeasureError::Timeout {
                    what: what.to_string(),
                    seconds: timeout.as_secs_f64(),
                });
            }
            Err(source) => {
                return Err(MeasureError::Spawn {
                    what: what.to_string(),
                    source,
                })
            }
        }
    };
    Ok(Output {
        status,
        stdout: out.join().unwrap_or_default(),
        stderr: err.join().unwrap_or_default(),
    })
}
