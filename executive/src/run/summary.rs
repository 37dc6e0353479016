//! What a finished `octohil run` reports beyond the tracking metrics: why
//! it stopped, its processes, the real-time facts, the timings and misses,
//! the events, the links' counts. Plain serialisable data, filled by the
//! loop and the set-up; nothing here runs anything.

use io::wire::LinkCounts;
use serde::Serialize;

use crate::cycle::events::{EventJson, Misses, TimingSummary, Timings};
use crate::cycle::RunResult;
use crate::rt::RealtimeJson;

/// Why the loop stopped before its last cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// SIGINT.
    Interrupted,
    /// SIGTERM.
    Terminated,
    /// `stop_after` consecutive misses.
    TooManyMisses,
    /// The controller exited and `respawn` is off.
    ControllerExited,
    /// The plant exited or stopped answering.
    PlantLost,
    /// The vehicle diverged.
    Diverged,
}

impl StopReason {
    /// The JSON's `stop_reason`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Interrupted => "sigint",
            Self::Terminated => "sigterm",
            Self::TooManyMisses => "too_many_misses",
            Self::ControllerExited => "controller_exited",
            Self::PlantLost => "plant_lost",
            Self::Diverged => "diverged",
        }
    }

    /// The process exit code for this stop.
    #[must_use]
    pub fn exit_code(self) -> u8 {
        match self {
            Self::Interrupted => 130,
            Self::Terminated => 143,
            _ => 1,
        }
    }
}

/// One process of the run.
#[derive(Clone, Debug, Serialize)]
pub struct ProcessJson {
    /// `executive`, `plant` or `controller`.
    pub role: &'static str,
    /// Its pid.
    pub pid: u32,
}

/// Everything `octohil run` reports besides the metrics.
#[derive(Clone, Debug, Serialize)]
pub struct RunExtras {
    /// `sigint`, `sigterm`, `too_many_misses`, ...; `null` when completed.
    pub stop_reason: Option<&'static str>,
    /// `realtime` or `afap`.
    pub mode: &'static str,
    /// The fallback policy.
    pub policy: &'static str,
    /// Latency percentiles.
    pub timing: TimingSummary,
    /// The histograms themselves (attached to the log).
    #[serde(skip)]
    pub timings: Timings,
    /// Miss counts by cause.
    pub misses: Misses,
    /// What happened, in order.
    pub events: Vec<EventJson>,
    /// Events that did not fit in the list.
    pub events_dropped: u64,
    /// Real-time facts.
    pub realtime: RealtimeJson,
    /// Every process of the run.
    pub processes: Vec<ProcessJson>,
    /// Trace rows dropped because the writer fell behind (real time only).
    pub trace_dropped: u64,
    /// Heap allocations of each process's cycle thread after warm-up.
    pub allocations: AllocationsJson,
    /// The flight-board link, when the controller is behind one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<LinkJson>,
    /// The flight-board link, when the plant is behind one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plant_link: Option<LinkJson>,
}

/// The `link` object of `run --json`: the link and what it threw away, by
/// cause, as the bridge last reported.
#[derive(Clone, Debug, Serialize)]
pub struct LinkJson {
    /// The link, as given.
    pub spec: String,
    /// `f64` or `f32`.
    pub precision: &'static str,
    /// Counts by cause: `lost`, `duplicated`, `stale`, `ahead`, `crc`,
    /// `framing`, `oversize`, `malformed`.
    pub counts: std::collections::BTreeMap<&'static str, u32>,
}

impl LinkJson {
    /// The object for `spec` with the counts the bridge last reported.
    #[must_use]
    pub fn new(
        spec: &io::spec::LinkSpec,
        precision: io::link::Precision,
        counts: &LinkCounts,
    ) -> Self {
        Self {
            spec: spec.to_string(),
            precision: precision.as_str(),
            counts: counts.named().into_iter().collect(),
        }
    }
}

/// Heap allocations on the cycle path after warm-up, per process (the
/// largest a role reported during the run).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct AllocationsJson {
    /// The executive's cycle thread.
    pub executive: u64,
    /// The plant's.
    pub plant: u64,
    /// The controller's (over every controller process of the run).
    pub controller: u64,
}

/// The result of `octohil run`.
pub struct RunOutput {
    /// Metrics and outcome, as `sim` reports them.
    pub result: RunResult,
    /// Why it stopped early, if it did.
    pub stop: Option<StopReason>,
    /// The rest of the report.
    pub extras: RunExtras,
    /// Wall time of the loop [s].
    pub wall_time_s: f64,
}
