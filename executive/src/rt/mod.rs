//! Real time on Linux: the clock, absolute sleeps, and the set-up of a
//! cycle thread (SCHED_FIFO priority, CPU affinity, locked memory, the CPU
//! DMA latency request), with what the run reports of them.
//!
//! - [`Clock`] and [`MonotonicClock`] (from `io::clock`, where every
//!   transport's deadline is defined): time as the loop reads it;
//! - [`host`]: facts of the host (kernel, preemption model, CPUs, memory);
//! - [`alloc_count`]: the allocation counter of the cycle threads.
//!
//! Owns every system call that touches scheduling or time; the executive and
//! the roles call these and record what they got. Each set-up step that
//! fails for want of privilege is reported, never fatal: the loop still runs,
//! with worse timing, and says so.

use std::fs::File;
use std::io::Write as _;

use serde::Serialize;
use thread_priority::{
    set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy, ThreadPriority,
    ThreadPriorityValue, ThreadSchedulePolicy,
};

pub mod alloc_count;
pub mod host;

pub use io::clock::{monotonic_ns, Clock, MonotonicClock};

/// Sleeps until CLOCK_MONOTONIC reaches `t_ns` ([`MonotonicClock`]'s
/// absolute sleep).
pub fn sleep_until(t_ns: u64) {
    MonotonicClock.sleep_until(t_ns);
}

/// What a cycle thread asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RealtimeRequest {
    /// SCHED_FIFO priority (1-99); `None` keeps the normal scheduler.
    pub priority: Option<u8>,
    /// CPU to pin the thread to.
    pub cpu: Option<usize>,
    /// Lock all current and future memory (mlockall).
    pub lock_memory: bool,
}

/// What a cycle thread got.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RealtimeReport {
    /// `SCHED_FIFO` or `SCHED_OTHER`.
    pub sched_policy: String,
    /// The SCHED_FIFO priority in force, if any.
    pub priority: Option<u8>,
    /// The CPU the thread is pinned to, if any.
    pub affinity: Option<usize>,
    /// True when mlockall succeeded.
    pub mlockall: bool,
    /// Why a request was not granted, one line each.
    pub refused: Vec<String>,
}

/// Applies `request` to the calling thread and reports what took effect.
pub fn setup_current_thread(request: &RealtimeRequest) -> RealtimeReport {
    let mut report = RealtimeReport {
        sched_policy: "SCHED_OTHER".to_string(),
        ..RealtimeReport::default()
    };
    if let Some(cpu) = request.cpu {
        let mut set = nix::sched::CpuSet::new();
        let pinned = set
            .set(cpu)
            .and_then(|()| nix::sched::sched_setaffinity(nix::unistd::Pid::from_raw(0), &set));
        match pinned {
            Ok(()) => report.affinity = Some(cpu),
            Err(e) => report.refused.push(format!("CPU affinity {cpu}: {e}")),
        }
    }
    if let Some(p) = request.priority {
        let result = ThreadPriorityValue::try_from(p)
            .map_err(|e| format!("{e:?}"))
            .and_then(|v| {
                set_thread_priority_and_policy(
                    thread_native_id(),
                    ThreadPriority::Crossplatform(v),
                    ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
                )
                .map_err(|e| format!("{e:?}"))
            });
        match result {
            Ok(()) => {
                report.sched_policy = "SCHED_FIFO".to_string();
                report.priority = Some(p);
            }
            Err(e) => report.refused.push(format!("SCHED_FIFO priority {p}: {e}")),
        }
    }
    if request.lock_memory {
        use nix::sys::mman::{mlockall, MlockAllFlags};
        match mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE) {
            Ok(()) => report.mlockall = true,
            Err(e) => report.refused.push(format!("mlockall: {e}")),
        }
    }
    report
}

/// Holds `/dev/cpu_dma_latency` at 0 µs while alive: the kernel keeps the
/// CPUs out of deep idle states, which cuts wake-up latency (on this project's
/// VM an iceoryx2 event wake-up fell from ~46 µs to ~6 µs).
pub struct DmaLatencyGuard {
    _file: File,
}

impl DmaLatencyGuard {
    /// Requests zero latency; the reason it could not, otherwise.
    pub fn hold() -> Result<Self, String> {
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/cpu_dma_latency")
            .map_err(|e| format!("/dev/cpu_dma_latency: {e}"))?;
        file.write_all(&0i32.to_ne_bytes())
            .map_err(|e| format!("/dev/cpu_dma_latency: {e}"))?;
        Ok(Self { _file: file })
    }
}

/// The real-time facts of the run (the `realtime` object).
#[derive(Clone, Debug, Serialize)]
pub struct RealtimeJson {
    /// `SCHED_FIFO` or `SCHED_OTHER` (the executive's cycle thread).
    pub sched_policy: String,
    /// SCHED_FIFO priority in force.
    pub priority: Option<u8>,
    /// CPU of the cycle threads.
    pub affinity: Option<usize>,
    /// mlockall in force in the executive.
    pub mlockall: bool,
    /// /dev/cpu_dma_latency held at 0.
    pub dma_latency_held: bool,
    /// What was asked for and refused.
    pub refused: Vec<String>,
}

impl RealtimeJson {
    /// A cycle thread that asked for nothing and got nothing (a run that
    /// never started, a test).
    #[must_use]
    pub fn none() -> Self {
        Self {
            sched_policy: "SCHED_OTHER".to_string(),
            priority: None,
            affinity: None,
            mlockall: false,
            dma_latency_held: false,
            refused: Vec::new(),
        }
    }
}
