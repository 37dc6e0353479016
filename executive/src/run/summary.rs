//! What a finished `octohil run` reports beyond the tracking metrics: why
//! it stopped, its processes, the real-time facts, the timings and misses,
//! the events, the links' counts. Plain serialisable data, filled by the
//! loop and the set-up; nothing here runs anything.

use std::fmt::Write as _;

use io::wire::LinkCounts;
use serde::Serialize;

use crate::cycle::events::{EventJson, Misses, TimingSummary, Timings};
use crate::cycle::RunResult;
use crate::rt::RealtimeJson;
use crate::table::{Column, Table};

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
    /// A role never became ready (a board that would not answer, a process
    /// that would not start): no cycle ran.
    StartupFailed,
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
            Self::StartupFailed => "startup_failed",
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
    /// The CPU time it had used when the loop ended, user and system [s]
    /// (`null` when it could not be read): the price of spinning and
    /// polling is read here.
    pub cpu_time_s: Option<f64>,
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
    /// The spinning release (`--spin-us`).
    pub spin: SpinJson,
    /// The polled hops (`--poll-us`).
    pub poll: PollJson,
    /// The bridge to a PX4 board, when the controller is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mavlink: Option<MavlinkJson>,
    /// The bridge to ArduPilot SITL, when the controller is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ardupilot: Option<ArdupilotJson>,
    /// Why the run could not start (with `stop_reason` `startup_failed`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The `ardupilot` object of `run --json`: the servo packets the bridge
/// had from ArduPilot SITL and what it did with them. Field for field
/// `io::wire::ArdupilotFigures`, which is the zero-copy wire type of a crate
/// without serde: the orphan rule keeps a derive off it here.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ArdupilotJson {
    /// Packets of a new frame.
    pub frames: u32,
    /// Packets of a frame already answered, answered again without a step.
    pub repeated: u32,
    /// New frames that came after their cycle's answer was due (real time).
    pub late: u32,
    /// Frames whose packets never arrived (the frame count skipped them).
    pub lost: u32,
    /// The last state sent again after a silence (lockstep).
    pub resent: u32,
    /// ArduPilot started again (its frame count went back).
    pub restarts: u32,
    /// Datagrams that were not servo packets.
    pub garbled: u32,
    /// Channels in its packets (16 or 32).
    pub channels: u32,
}

impl From<io::wire::ArdupilotFigures> for ArdupilotJson {
    fn from(f: io::wire::ArdupilotFigures) -> Self {
        Self {
            frames: f.frames,
            repeated: f.repeated,
            late: f.late,
            lost: f.lost,
            resent: f.resent,
            restarts: f.restarts,
            garbled: f.garbled,
            channels: f.channels,
        }
    }
}

/// The `mavlink` object of `run --json`: what the bridge to a PX4 board
/// sent and received by kind, what it ignored and forwarded, and how old
/// the applied commands were when applied (since the bridge received them).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct MavlinkJson {
    /// Messages by kind.
    pub messages: MavlinkMessagesJson,
    /// Messages received that were neither used nor forwarded (with no
    /// ground station, everything PX4 says besides its commands), and
    /// lockstep commands that answered an older sample.
    pub ignored: u32,
    /// Frames passed between the board and the ground station.
    pub forwarded: ForwardedJson,
    /// Damaged frames and runs of noise thrown away.
    pub garbled: u32,
    /// Messages to the board that missed their write deadline.
    pub late_sends: u32,
    /// Age of the command each cycle applied, since its receipt [µs].
    pub command_age_us: AgeJson,
}

/// Messages by kind (`mavlink.messages`).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct MavlinkMessagesJson {
    /// Sent.
    pub hil_sensor: u32,
    /// Sent.
    pub hil_gps: u32,
    /// Sent.
    pub hil_state_quaternion: u32,
    /// Received.
    pub hil_actuator_controls: u32,
    /// Received.
    pub heartbeat: u32,
    /// Received (and answered when they ask a HIL message's rate).
    pub command_long: u32,
}

/// `mavlink.forwarded`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ForwardedJson {
    /// Board to ground station.
    pub to_ground_station: u32,
    /// Ground station to board.
    pub from_ground_station: u32,
}

/// Percentiles of an age [µs]; null without samples.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct AgeJson {
    /// Median.
    pub p50: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
}

impl MavlinkJson {
    /// From the bridge's last figures and the ages the loop recorded.
    #[must_use]
    pub fn new(f: &io::wire::MavlinkFigures, ages: &logs::Latency) -> Self {
        let ages = ages.summary();
        Self {
            messages: MavlinkMessagesJson {
                hil_sensor: f.sensor_sent,
                hil_gps: f.gps_sent,
                hil_state_quaternion: f.state_quaternion_sent,
                hil_actuator_controls: f.actuator_controls,
                heartbeat: f.heartbeats,
                command_long: f.command_longs,
            },
            ignored: f.ignored,
            forwarded: ForwardedJson {
                to_ground_station: f.to_ground_station,
                from_ground_station: f.from_ground_station,
            },
            garbled: f.garbled,
            late_sends: f.late_sends,
            command_age_us: AgeJson {
                p50: ages.p50_us,
                p99: ages.p99_us,
                max: ages.max_us,
            },
        }
    }
}

/// The `spin` object of `run --json`: the spinning release's window, the
/// sleeps that overslept it, and the share of the loop's time spent
/// spinning (the CPU it costs).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct SpinJson {
    /// The window [µs]; 0 when the release sleeps all the way.
    pub window_us: u64,
    /// Cycles whose sleep woke after the release, with nothing left to spin.
    pub overslept: u64,
    /// Time spinning over the loop's wall time.
    pub spin_share: f64,
}

/// The `poll` object of `run --json`: the polled hops' window. What they
/// cost is each process's `cpu_time_s` under `processes`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct PollJson {
    /// The window either side of each release [µs]; 0 when every hop
    /// blocks on its event.
    pub window_us: u64,
}

impl RunExtras {
    /// The readable table `run` prints after the metrics.
    #[must_use]
    pub fn to_table(&self) -> String {
        let x = self;
        let mut o = String::new();
        let _ = writeln!(
            o,
            "mode {} | policy {} | {}{} on {} | mlockall {} | dma latency held {}",
            x.mode,
            x.policy,
            x.realtime.sched_policy,
            x.realtime
                .priority
                .map_or_else(String::new, |p| format!(" priority {p}")),
            x.realtime
                .affinity
                .map_or_else(|| "any CPU".to_string(), |c| format!("CPU {c}")),
            x.realtime.mlockall,
            x.realtime.dma_latency_held
        );
        let figure = |header| Column::right(header).width(10);
        let mut timing = Table::new([
            Column::left("timing [us]").width(22),
            figure("p50"),
            figure("p90"),
            figure("p99"),
            figure("p99.9"),
            figure("max"),
            Column::right("count").width(9),
        ]);
        let t = &x.timing;
        for (name, s) in [
            ("wakeup", &t.wakeup),
            ("release_lag", &t.release_lag),
            ("state_to_controller", &t.state_to_controller),
            ("controller_compute", &t.controller_compute),
            ("wrench_to_apply", &t.wrench_to_apply),
            ("cycle", &t.cycle),
            ("round_trip", &t.round_trip),
            ("link_round_trip", &t.link_round_trip),
            ("plant_link_round_trip", &t.plant_link_round_trip),
        ] {
            if (name == "link_round_trip" && x.link.is_none())
                || (name == "plant_link_round_trip" && x.plant_link.is_none())
            {
                continue;
            }
            let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
            timing.row([
                name.to_string(),
                f(s.p50_us),
                f(s.p90_us),
                f(s.p99_us),
                f(s.p999_us),
                f(s.max_us),
                s.count.to_string(),
            ]);
        }
        o.push_str(&timing.text());
        let m = &x.misses;
        let _ = writeln!(
            o,
            "allocations after warm-up: executive {} plant {} controller {}",
            x.allocations.executive, x.allocations.plant, x.allocations.controller
        );
        let _ = writeln!(o, "misses: host_late {} late_wakeups {} catch_up {} controller_late {} non_finite {} out_of_limit {} stale {} out_of_order {} fallback_applied {}",
            m.host_late, m.late_wakeups, m.catch_up, m.controller_late, m.non_finite, m.out_of_limit, m.stale, m.out_of_order, m.fallback_applied);
        for (side, l) in [("controller", &x.link), ("plant", &x.plant_link)] {
            let Some(l) = l else { continue };
            let counts: Vec<String> = l.counts.iter().map(|(k, v)| format!("{k} {v}")).collect();
            let _ = writeln!(
                o,
                "{side} link {} ({}): {}",
                l.spec,
                l.precision,
                counts.join(" ")
            );
        }
        for e in &x.events {
            let _ = writeln!(o, "event at cycle {}: {} ({})", e.cycle, e.kind, e.detail);
        }
        if let Some(e) = &x.error {
            let _ = writeln!(o, "the run could not start: {e}");
        }
        o
    }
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
