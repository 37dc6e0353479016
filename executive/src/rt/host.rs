//! Facts of the host a run reports: the wall clock (the log's time base),
//! the kernel and its preemption model, the CPUs, this process's peak
//! memory. Read from `/proc` and `/sys`; nothing here changes the host.

use std::collections::BTreeMap;
use std::time::{SystemTime, UNIX_EPOCH};

/// Now, in nanoseconds since the Unix epoch (the log's time base).
#[must_use]
pub fn unix_now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

fn read_trimmed(path: &str) -> Option<String> {
    std::fs::read_to_string(path)
        .ok()
        .map(|s| s.trim().to_string())
}

/// The kernel's preemption model, as far as the host tells: `PREEMPT_RT`,
/// the dynamic model in force (`full`, `voluntary`, `none`, `lazy`), or what
/// the kernel's version string names.
#[must_use]
pub fn preemption_model() -> String {
    if read_trimmed("/sys/kernel/realtime").as_deref() == Some("1") {
        return "PREEMPT_RT".to_string();
    }
    // With PREEMPT_DYNAMIC the model in force is the one in parentheses.
    for path in [
        "/sys/kernel/debug/sched/preempt",
        "/sys/kernel/sched/preempt",
    ] {
        if let Some(text) = read_trimmed(path) {
            if let Some(active) = text
                .split_whitespace()
                .find(|w| w.starts_with('(') && w.ends_with(')'))
            {
                return active.trim_matches(['(', ')']).to_string();
            }
        }
    }
    let version = read_trimmed("/proc/sys/kernel/version").unwrap_or_default();
    for model in ["PREEMPT_RT", "PREEMPT_DYNAMIC", "PREEMPT_LAZY", "PREEMPT"] {
        if version.contains(model) {
            return model.to_string();
        }
    }
    "none (voluntary or server)".to_string()
}

/// The host's facts that bear on timing, for the log's metadata.
#[must_use]
pub fn host_metadata() -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    if let Some(k) = read_trimmed("/proc/sys/kernel/osrelease") {
        m.insert("kernel".to_string(), k);
    }
    if let Some(v) = read_trimmed("/proc/sys/kernel/version") {
        m.insert("kernel_version".to_string(), v);
    }
    m.insert("preemption".to_string(), preemption_model());
    // Counted from /proc/cpuinfo: the calling thread may be pinned already,
    // and `available_parallelism` counts its affinity mask.
    if let Ok(info) = std::fs::read_to_string("/proc/cpuinfo") {
        let cpus = info.lines().filter(|l| l.starts_with("processor")).count();
        m.insert("cpus_online".to_string(), cpus.to_string());
    }
    if let Some(cpu) = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|c| {
        c.lines()
            .find(|l| l.starts_with("model name"))
            .and_then(|l| l.split_once(':'))
            .map(|(_, v)| v.trim().to_string())
    }) {
        m.insert("cpu_model".to_string(), cpu);
    }
    m
}

/// This process's peak resident set so far [KiB], from Linux's
/// `/proc/self/status` (`VmHWM`); `None` elsewhere.
#[must_use]
pub fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// The CPU time a process has used so far, user and system [s], from
/// `/proc/PID/stat`; `None` when it cannot be read (the process is gone).
#[must_use]
pub fn cpu_time_s(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces:
    // count the fields after its closing one. utime and stime are fields
    // 14 and 15, in clock ticks.
    let rest = &stat[stat.rfind(')')? + 1..];
    let mut fields = rest.split_ascii_whitespace().skip(11);
    let utime: u64 = fields.next()?.parse().ok()?;
    let stime: u64 = fields.next()?.parse().ok()?;
    let ticks = nix::unistd::sysconf(nix::unistd::SysconfVar::CLK_TCK)
        .ok()
        .flatten()
        .filter(|&t| t > 0)?;
    Some((utime + stime) as f64 / ticks as f64)
}

#[cfg(test)]
mod tests {
    #[test]
    #[cfg(target_os = "linux")]
    fn this_process_has_a_peak_resident_set() {
        let kib = super::peak_rss_kib().expect("VmHWM in /proc/self/status");
        // A test binary is at least a few hundred KiB resident.
        assert!(kib > 100, "{kib} KiB");
    }

    #[test]
    #[cfg(target_os = "linux")]
    fn this_process_has_used_cpu_time_and_a_missing_one_has_none() {
        let own = super::cpu_time_s(std::process::id()).expect("/proc/self/stat");
        assert!((0.0..1e6).contains(&own), "{own}");
        // Pids wrap far below u32::MAX: no process has this one.
        assert_eq!(super::cpu_time_s(u32::MAX), None);
    }
}
