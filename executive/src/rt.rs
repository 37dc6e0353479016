//! Real time on Linux: the clock, absolute sleeps, and the set-up of a
//! cycle thread (SCHED_FIFO priority, CPU affinity, locked memory, the CPU
//! DMA latency request).
//!
//! Owns every system call that touches scheduling or time; the executive and
//! the roles call these and record what they got. Each set-up step that
//! fails for want of privilege is reported, never fatal: the loop still runs,
//! with worse timing, and says so.

use std::fs::File;
use std::io::Write as _;
use std::time::{Duration, Instant};

use nix::sys::time::TimeSpec;
use nix::time::{clock_gettime, clock_nanosleep, ClockId, ClockNanosleepFlags};
use serde::Serialize;
use thread_priority::{
    set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy, ThreadPriority,
    ThreadPriorityValue, ThreadSchedulePolicy,
};

/// CLOCK_MONOTONIC now [ns]. The same clock in every process of the host, so
/// timestamps in messages compare across processes.
#[must_use]
pub fn monotonic_ns() -> u64 {
    match clock_gettime(ClockId::CLOCK_MONOTONIC) {
        Ok(ts) => (ts.tv_sec() as u64) * 1_000_000_000 + ts.tv_nsec() as u64,
        // CLOCK_MONOTONIC cannot fail on Linux; 0 keeps the types simple.
        Err(_) => 0,
    }
}

/// The [`Instant`] of a CLOCK_MONOTONIC time `t_ns` (std's `Instant` is that
/// clock on Linux, but opaque).
#[must_use]
pub fn instant_at(t_ns: u64) -> Instant {
    let (now_i, now_ns) = (Instant::now(), monotonic_ns());
    if t_ns >= now_ns {
        now_i + Duration::from_nanos(t_ns - now_ns)
    } else {
        now_i
            .checked_sub(Duration::from_nanos(now_ns - t_ns))
            .unwrap_or(now_i)
    }
}

/// Sleeps until CLOCK_MONOTONIC reaches `t_ns`: an absolute sleep, so a late
/// wake-up never shifts the schedule that follows.
pub fn sleep_until(t_ns: u64) {
    let ts = TimeSpec::new((t_ns / 1_000_000_000) as i64, (t_ns % 1_000_000_000) as i64);
    loop {
        match clock_nanosleep(
            ClockId::CLOCK_MONOTONIC,
            ClockNanosleepFlags::TIMER_ABSTIME,
            &ts,
        ) {
            Err(nix::errno::Errno::EINTR) => continue,
            _ => return,
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absolute_sleep_never_returns_early() {
        let target = monotonic_ns() + 2_000_000;
        sleep_until(target);
        assert!(monotonic_ns() >= target);
        // A time in the past returns at once.
        sleep_until(monotonic_ns() - 1_000_000);
    }

    #[test]
    fn instants_and_monotonic_times_agree() {
        let t = monotonic_ns() + 5_000_000;
        let i = instant_at(t);
        let d = i.saturating_duration_since(Instant::now());
        assert!(
            d <= Duration::from_millis(6) && d >= Duration::from_millis(4),
            "{d:?}"
        );
    }
}
