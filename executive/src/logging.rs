//! From a run to its MCAP log: the record of each cycle, what the run is,
//! and where the file goes.
//!
//! Owns the mapping of the executive's types onto `logs`' records and the
//! default file name; the writing itself is `logs::writer`'s.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use logs::{CycleLog, LogError, LogSink, RunInfo};

use crate::config::{Config, Scenario};
use crate::sim::CycleRecord;

/// What the run is, for the log's first message.
#[must_use]
pub fn run_info(s: &Scenario) -> RunInfo {
    RunInfo {
        controller: s.law.as_str().to_string(),
        noise: s.noise_preset.as_str().to_string(),
        seed: s.seed,
        formulation: "twistor".to_string(),
        rate_hz: s.rate_hz,
        planned_cycles: s.cycles,
    }
}

/// Now, in nanoseconds since the Unix epoch (the log's time base).
#[must_use]
pub fn unix_now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// The log record of one cycle: `log_time` is the scheduled release
/// `epoch + k T`, `publish_time` when it was recorded.
#[must_use]
pub fn cycle_log(c: &CycleRecord, epoch_ns: u64, period_ns: u64, publish_ns: u64) -> CycleLog {
    let q = &c.measured.attitude;
    CycleLog {
        cycle: c.k,
        log_time_ns: epoch_ns + c.k * period_ns,
        publish_time_ns: publish_ns,
        position_error: c.position_error.into(),
        attitude_error: c.attitude_error.into(),
        surface: c.command.surface.to_array(),
        wrench: c.command.wrench.to_array(),
        unsaturated: c.command.unsaturated.to_array(),
        position: c.measured.position.into(),
        attitude: [q.w, q.i, q.j, q.k],
        velocity: c.measured.velocity.into(),
        angular_velocity: c.measured.angular_velocity.into(),
        axis_thrust: c.rotors.axis_thrust,
        rotor_speed: c.rotors.rotor_speed,
        fallback: false,
    }
}

/// The default log of `octohil run`: `runs/run-<unix seconds>-<pid>.mcap`.
#[must_use]
pub fn default_path() -> PathBuf {
    PathBuf::from("runs").join(format!(
        "run-{}-{}.mcap",
        unix_now_ns() / 1_000_000_000,
        std::process::id()
    ))
}

/// Opens the log of a run of `scenario` under `config`, with the resolved
/// configuration and the versions as metadata.
pub fn open(path: &Path, scenario: &Scenario, config: &Config) -> Result<LogSink, LogError> {
    let mut metadata = BTreeMap::new();
    metadata.insert(
        "config".to_string(),
        serde_json::to_string(config).unwrap_or_default(),
    );
    metadata.insert(
        "octohil_version".to_string(),
        env!("CARGO_PKG_VERSION").to_string(),
    );
    if let Ok(kernel) = std::fs::read_to_string("/proc/sys/kernel/osrelease") {
        metadata.insert("kernel".to_string(), kernel.trim().to_string());
    }
    LogSink::create(path, &run_info(scenario), metadata)
}
