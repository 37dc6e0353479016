//! A raw iceoryx2 round trip between two processes, with nothing of the
//! executive in it: the floor of the executive's state -> controller ->
//! wrench round trip.
//!
//! The pinging side (this process) sends a message every period on an
//! absolute schedule and waits for its echo; the echo side (`octohil
//! bench-echo`, [`echo_main`]) answers each at once. Both run SCHED_FIFO on
//! the same CPU as the executive's cycle threads, and both wait in the
//! kernel (ppoll), as the executive and its roles do; or, as with polled
//! hops ([`Wait::Polled`]), on two CPUs, each polling in a window around
//! when its message is due and skipping the wake-ups inside it.

use std::io::BufRead as _;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use io::ipc::IpcNode;
use io::transport::Sender as _;
use io::wire::StateMessage;
use logs::Latency;

use super::measure::{MeasureError, PRIORITY};
use super::stats::Figures;
use crate::rt::{monotonic_ns, setup_current_thread, sleep_until, RealtimeRequest};

/// The message that tells the echo side to exit.
const STOP: u32 = u32::MAX;
/// Round trips before the measured ones (page faults, first wake-ups).
const WARM_UP: u64 = 100;
/// The echo side exits after this long without a message.
const ECHO_IDLE: Duration = Duration::from_secs(10);

/// How the pinging side waits for the echo.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wait {
    /// The executive's wake-up mode: waits bounded by its deadline (0.8 T),
    /// which on a VM costs a timer reprogramming per wait.
    Deadline,
    /// One long wait (no short timer armed).
    Long,
    /// Polled hops: the echo side on `cpu` polls from [`POLL_US`] before
    /// each ping until as long after it, the pinging side on the next CPU
    /// polls for the echo until then; wake-ups only outside the windows.
    Polled,
}

/// The window of [`Wait::Polled`] [µs], the polled executive's
/// ([`super::rounds::POLL_US`]).
pub const POLL_US: u64 = super::rounds::POLL_US;

/// The echo side's polling: where its windows go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EchoPolling {
    /// The pinging side's period [ns].
    pub period_ns: u64,
}

/// The calling thread at the bench's priority on `cpu`, memory locked; what
/// the OS refused is said on stderr under `who`.
fn realtime(who: &str, cpu: usize) {
    let report = setup_current_thread(&RealtimeRequest {
        priority: Some(PRIORITY),
        cpu: Some(cpu),
        lock_memory: true,
    });
    for r in &report.refused {
        eprintln!("{who}: refused: {r}");
    }
}

/// The echo side: answers every message on `ping` on `pong`, until told to
/// stop or idle for [`ECHO_IDLE`]. Prints `ready` once subscribed.
pub fn echo_main(
    run_id: &str,
    cpu: usize,
    polling: Option<EchoPolling>,
) -> Result<(), MeasureError> {
    realtime("octohil bench-echo", cpu);
    let node = IpcNode::new(run_id, "echo")?;
    let mut rx = node.receiver::<StateMessage>("ping")?;
    let mut tx = node.sender::<StateMessage>("pong")?;
    println!("ready");
    let mut last = Instant::now();
    let mut poll_until = 0;
    while last.elapsed() < ECHO_IDLE {
        // The controller's wait: long, only to notice the end.
        let deadline = io::clock::after(Duration::from_millis(100));
        if let Some(m) = rx.receive_polling(std::mem::take(&mut poll_until), deadline)? {
            if m.status == STOP {
                return Ok(());
            }
            let window = u64::from(m.poll_ns);
            match polling.filter(|_| window > 0) {
                Some(p) => {
                    tx.send_to_poller(&m, m.due_ns + window)?;
                    let next = m.due_ns + p.period_ns;
                    sleep_until(next.saturating_sub(window));
                    poll_until = next + window;
                }
                None => tx.send(&m)?,
            }
            last = Instant::now();
        }
    }
    Ok(())
}

/// Kills the echo process unless it was waited for.
struct EchoChild(Option<Child>);

impl Drop for EchoChild {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// `samples` raw round trips paced at `period_ns`, against `exe
/// bench-echo` (the `octohil` binary) as the echo side, on `cpu`.
///
/// The pinging side is a thread of its own, so the real-time priority and
/// the pinning end with it (processes started later do not inherit them).
pub fn measure(
    exe: &Path,
    period_ns: u64,
    samples: u64,
    wait: Wait,
    cpu: usize,
) -> Result<Figures, MeasureError> {
    std::thread::scope(|s| {
        s.spawn(|| measure_here(exe, period_ns, samples, wait, cpu))
            .join()
            .unwrap_or_else(|_| {
                Err(MeasureError::Output {
                    what: "raw round trip".to_string(),
                    detail: "the pinging thread panicked".to_string(),
                })
            })
    })
}

fn measure_here(
    exe: &Path,
    period_ns: u64,
    samples: u64,
    wait: Wait,
    cpu: usize,
) -> Result<Figures, MeasureError> {
    let run_id = format!(
        "bench-{}-{}",
        std::process::id(),
        monotonic_ns() % 1_000_000_000
    );
    let node = IpcNode::new(&run_id, "ping")?;
    let _channels = [
        node.create_channel::<StateMessage>("ping")?,
        node.create_channel::<StateMessage>("pong")?,
    ];
    let mut tx = node.sender::<StateMessage>("ping")?;
    let mut rx = node.receiver::<StateMessage>("pong")?;
    let what = format!("{} bench-echo", exe.display());
    let poll_us = if wait == Wait::Polled { POLL_US } else { 0 };
    let mut child = Command::new(exe)
        .args(["bench-echo", "--run-id", &run_id, "--cpu", &cpu.to_string()])
        .args(["--poll-us", &poll_us.to_string()])
        .args(["--period-ns", &period_ns.to_string()])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|source| MeasureError::Spawn {
            what: what.clone(),
            source,
        })?;
    let stdout = child.stdout.take();
    let mut guard = EchoChild(Some(child));
    let mut line = String::new();
    if let Some(out) = stdout {
        let _ = std::io::BufReader::new(out).read_line(&mut line);
    }
    if line.trim() != "ready" {
        return Err(MeasureError::Output {
            what,
            detail: "the echo side did not start (no `ready`)".to_string(),
        });
    }
    // Polled hops put the pinging side (the executive's) on a CPU of its own.
    let cpus = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let own_cpu = if wait == Wait::Polled {
        (cpu + 1) % cpus
    } else {
        cpu
    };
    realtime("octohil bench: raw round trip", own_cpu);
    let result = ping(&mut tx, &mut rx, period_ns, samples, wait);
    let _ = tx.send(&StateMessage {
        status: STOP,
        ..StateMessage::default()
    });
    if let Some(mut c) = guard.0.take() {
        let deadline = Instant::now() + Duration::from_secs(2);
        while matches!(c.try_wait(), Ok(None)) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(5));
        }
        guard.0 = Some(c);
    }
    drop(guard);
    Ok(Figures::from(&result?.summary()))
}

/// The measuring loop; the round trips after the warm-up.
fn ping(
    tx: &mut io::ipc::IpcSender<StateMessage>,
    rx: &mut io::ipc::IpcReceiver<StateMessage>,
    period_ns: u64,
    samples: u64,
    wait: Wait,
) -> Result<Latency, MeasureError> {
    let mut ns = Latency::new();
    let t0 = monotonic_ns() + 10 * period_ns;
    let slice = match wait {
        Wait::Deadline | Wait::Polled => Duration::from_nanos(period_ns * 4 / 5),
        Wait::Long => Duration::from_secs(1),
    };
    let window_ns = if wait == Wait::Polled {
        POLL_US * 1000
    } else {
        0
    };
    let mut lost_in_a_row = 0;
    for k in 0..samples + WARM_UP {
        let due = t0 + k * period_ns;
        sleep_until(due);
        let sent = monotonic_ns();
        let message = StateMessage {
            cycle: k,
            sent_ns: sent,
            due_ns: due,
            poll_ns: u32::try_from(window_ns).unwrap_or(u32::MAX),
            ..StateMessage::default()
        };
        // The echo side's first wait has no window: wake it.
        if window_ns > 0 && k > 0 {
            tx.send_to_poller(&message, due + window_ns)?;
        } else {
            tx.send(&message)?;
        }
        let give_up = Instant::now() + Duration::from_secs(1);
        let mut answered = false;
        let mut poll_until = if window_ns > 0 { due + window_ns } else { 0 };
        while Instant::now() < give_up {
            let until = std::mem::take(&mut poll_until);
            match rx.receive_polling(until, io::clock::after(slice))? {
                Some(back) if back.cycle == k => {
                    if k >= WARM_UP {
                        ns.record(monotonic_ns().saturating_sub(sent));
                    }
                    answered = true;
                    break;
                }
                _ => {}
            }
        }
        lost_in_a_row = if answered { 0 } else { lost_in_a_row + 1 };
        if lost_in_a_row >= 3 {
            return Err(MeasureError::Output {
                what: "raw round trip".to_string(),
                detail: "the echo side stopped answering (3 messages lost in a row)".to_string(),
            });
        }
    }
    Ok(ns)
}
