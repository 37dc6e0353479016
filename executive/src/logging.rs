//! From a run to its MCAP log: the record of each cycle, what the run is,
//! the run's real-time facts as metadata, the attachments, and where the
//! file goes.
//!
//! Owns the mapping of the executive's types onto `logs`' records, the
//! metadata and the default file name; the writing itself is
//! `logs::writer`'s, on its own thread.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use logs::{
    CycleLog, CycleStatus, CycleTiming, LogAttachment, LogError, LogOptions, LogSink, Pose,
    RunInfo, Timings,
};

use crate::config::{Config, Scenario};
use crate::cycle::CycleRecord;
use crate::rt::host::{host_metadata, unix_now_ns};
use crate::rt::RealtimeJson;

/// What the run is, for the log's first message. `mode` is `sim`,
/// `realtime` or `afap`.
#[must_use]
pub fn run_info(s: &Scenario, mode: &str) -> RunInfo {
    RunInfo {
        controller: s.law.as_str().to_string(),
        noise: s.noise_preset.as_str().to_string(),
        seed: s.seed,
        formulation: s.formulation.as_str().to_string(),
        rate_hz: s.rate_hz,
        planned_cycles: s.cycles,
        mode: mode.to_string(),
        arm_length_m: s.rotors.params().arm_length_m,
        motor_level: false,
        faults: !s.faults.is_empty(),
        scenario: s.kind.as_str().to_string(),
    }
}

fn pose(p: &crate::cycle::Pose) -> Pose {
    let q = &p.attitude;
    Pose {
        position: p.position.into(),
        attitude: [q.w, q.i, q.j, q.k],
    }
}

/// Where a cycle sits on the log's time line.
#[derive(Clone, Copy, Debug)]
pub struct TimeBase {
    /// Cycle 0's scheduled release [ns since the Unix epoch].
    pub start_unix_ns: u64,
    /// The period [ns].
    pub period_ns: u64,
}

impl TimeBase {
    /// The scheduled release of cycle `k`.
    #[must_use]
    pub fn release(&self, k: u64) -> u64 {
        self.start_unix_ns + k * self.period_ns
    }
}

/// What a run's cycle records keep beyond what every log has: the parts
/// that cannot be drawn again from the log's configuration and seed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LogDetail {
    /// The measured state: a plant board measured it, or `[logs] measured`
    /// asks for it. A simulated plant's is its true state with the seeded
    /// noise, which `replay` draws again.
    pub measured: bool,
    /// The sliding variable: a board computed it. The project's own laws
    /// are pure functions of the measured state, which `replay` recomputes.
    pub surface: bool,
}

impl LogDetail {
    /// The detail a run with these links needs.
    #[must_use]
    pub fn of(config: &crate::config::Config) -> Self {
        Self {
            measured: config.executive.plant_link.is_some() || config.logs.measured,
            surface: config.executive.controller_link.is_some(),
        }
    }
}

/// The log record of one cycle: `log_time` is the scheduled release
/// `start + k T`, `publish_time` when it was recorded. The unsaturated
/// wrench is kept only when saturation changed it.
#[must_use]
pub fn cycle_log(
    c: &CycleRecord,
    (time, detail): (&TimeBase, LogDetail),
    publish_ns: u64,
    timing: &CycleTiming,
    status: &CycleStatus,
) -> CycleLog {
    let q = &c.measured.attitude;
    let (wrench, unsaturated) = (c.command.wrench, c.command.unsaturated);
    CycleLog {
        cycle: c.k,
        log_time_ns: time.release(c.k),
        publish_time_ns: publish_ns,
        position_error: c.position_error.into(),
        attitude_error: c.attitude_error.into(),
        surface: detail.surface.then(|| c.command.surface.to_array()),
        wrench: wrench.to_array(),
        // Compared by bits, so that reading it back as the wrench is exact
        // (a -0.0 against a 0.0 is kept).
        unsaturated: (unsaturated.to_array().map(f64::to_bits)
            != wrench.to_array().map(f64::to_bits))
        .then(|| unsaturated.to_array()),
        measured: detail.measured.then(|| logs::MeasuredState {
            position: c.measured.position.into(),
            attitude: [q.w, q.i, q.j, q.k],
            velocity: c.measured.velocity.into(),
            angular_velocity: c.measured.angular_velocity.into(),
        }),
        axis_thrust: c.rotors.axis_thrust,
        fallback: status.fallback,
        vehicle: pose(&c.vehicle),
        desired: pose(&c.desired),
        timing: *timing,
        status: *status,
        actuators: c.motors.map(|motors| logs::Actuators {
            motors,
            rotor_speed: c.rotors.rotor_speed,
            sensors: logs::SensorSample::from_array(c.sensors.unwrap_or([0.0; 12])),
        }),
        environment: c
            .environment
            .map(|(wind, rotor_efficiency)| logs::Environment {
                wind,
                rotor_efficiency,
            }),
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

/// What the executive's cycle thread got, for the log's metadata.
#[must_use]
pub fn realtime_metadata(r: &RealtimeJson) -> BTreeMap<String, String> {
    let mut m = host_metadata();
    let show = |v: Option<String>| v.unwrap_or_else(|| "none".to_string());
    m.insert("sched_policy".to_string(), r.sched_policy.clone());
    m.insert(
        "priority".to_string(),
        show(r.priority.map(|p| p.to_string())),
    );
    m.insert(
        "affinity".to_string(),
        show(r.affinity.map(|c| c.to_string())),
    );
    m.insert("mlockall".to_string(), r.mlockall.to_string());
    m.insert(
        "dma_latency_held".to_string(),
        r.dma_latency_held.to_string(),
    );
    m.insert("refused".to_string(), r.refused.join("; "));
    m
}

/// Opens the log of a run of `scenario` under `config` in `mode`, with the
/// resolved configuration, the versions and the host's facts as metadata.
pub fn open(
    path: &Path,
    scenario: &Scenario,
    config: &Config,
    mode: &str,
    tap: Option<Box<dyn logs::MessageTap>>,
) -> Result<LogSink, LogError> {
    let mut metadata = host_metadata();
    metadata.insert(
        "config".to_string(),
        serde_json::to_string(config).unwrap_or_default(),
    );
    metadata.insert(
        "octohil_version".to_string(),
        env!("CARGO_PKG_VERSION").to_string(),
    );
    metadata.insert("mode".to_string(), mode.to_string());
    let mut info = run_info(scenario, mode);
    info.motor_level = config.executive.motor_board();
    LogSink::create_tapped(path, &info, metadata, &LogOptions::default(), tap)
}

/// The log of a run flown offline, as `sim` and a campaign fly it: no
/// clock, so every cycle is waited for (nothing is dropped) and stamped as
/// if released on its schedule from the moment the log was opened.
pub struct OfflineLog {
    sink: LogSink,
    time: TimeBase,
    detail: LogDetail,
}

impl OfflineLog {
    /// Opens it (see [`open`]) with `mode` `sim`.
    pub fn open(path: &Path, scenario: &Scenario, config: &Config) -> Result<Self, LogError> {
        Ok(Self {
            sink: open(path, scenario, config, "sim", None)?,
            time: TimeBase {
                start_unix_ns: unix_now_ns(),
                period_ns: (1e9 / scenario.rate_hz).round() as u64,
            },
            detail: LogDetail::of(config),
        })
    }

    /// Logs one cycle.
    pub fn push(&self, c: &CycleRecord) {
        let (timing, status) = (CycleTiming::default(), CycleStatus::default());
        let scheduled = self.time.release(c.k);
        self.sink.push_waiting(&cycle_log(
            c,
            (&self.time, self.detail),
            scheduled,
            &timing,
            &status,
        ));
    }

    /// Writes the summary and closes the file.
    pub fn finish(self, summary_json: Option<String>) -> Result<(), LogError> {
        self.sink
            .finish(attachments(summary_json, None))
            .map(|_| ())
    }
}

/// The end-of-run attachments: the summary JSON and, for runs that measured
/// timing, each histogram as an HdrHistogram interval log.
#[must_use]
pub fn attachments(
    summary_json: Option<String>,
    timings: Option<(&Timings, &TimeBase, f64)>,
) -> Vec<LogAttachment> {
    let mut out = Vec::new();
    if let Some(json) = summary_json {
        out.push(LogAttachment {
            name: "summary.json".to_string(),
            media_type: "application/json".to_string(),
            data: json.into_bytes(),
        });
    }
    if let Some((t, time, length_s)) = timings {
        out.extend(t.attachments(time.start_unix_ns as f64 / 1e9, length_s));
    }
    out
}
