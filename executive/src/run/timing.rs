//! What the executive measures of each cycle: latency histograms, miss
//! counts by cause and the event list, all recorded without allocating.
//!
//! Histograms are HdrHistograms with fixed bounds (1 ns to 60 s, 3
//! significant digits), preallocated; a value out of range is clamped, never
//! a reason to allocate. Events go into a list with fixed capacity; events
//! past it are counted, not stored.

use hdrhistogram::Histogram;
use serde::Serialize;

/// Largest value a histogram holds [ns].
const HIGHEST_NS: u64 = 60_000_000_000;

/// One latency histogram.
pub struct Latency {
    hist: Histogram<u64>,
}

impl Latency {
    fn new() -> Self {
        // Bounds and precision are constants, so creation cannot fail.
        let hist = Histogram::new_with_bounds(1, HIGHEST_NS, 3)
            .unwrap_or_else(|_| unreachable!("constant histogram bounds are valid"));
        Self { hist }
    }

    /// Records one value [ns]; clamped into the histogram's range.
    #[inline]
    pub fn record(&mut self, ns: u64) {
        self.hist.saturating_record(ns.clamp(1, HIGHEST_NS));
    }

    /// The summary printed at the end of a run.
    #[must_use]
    pub fn summary(&self) -> LatencySummary {
        let h = &self.hist;
        let us = |ns: u64| ns as f64 / 1000.0;
        let count = h.len();
        let q = |p: f64| {
            if count == 0 {
                None
            } else {
                Some(us(h.value_at_quantile(p)))
            }
        };
        LatencySummary {
            p50_us: q(0.5),
            p90_us: q(0.9),
            p99_us: q(0.99),
            p999_us: q(0.999),
            max_us: if count == 0 { None } else { Some(us(h.max())) },
            count,
        }
    }

    /// The histogram itself.
    #[must_use]
    pub fn histogram(&self) -> &Histogram<u64> {
        &self.hist
    }
}

/// Percentiles of one histogram [µs]; `null` when nothing was recorded.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct LatencySummary {
    /// Median.
    pub p50_us: Option<f64>,
    /// 90th percentile.
    pub p90_us: Option<f64>,
    /// 99th percentile.
    pub p99_us: Option<f64>,
    /// 99.9th percentile.
    pub p999_us: Option<f64>,
    /// Largest.
    pub max_us: Option<f64>,
    /// Values recorded.
    pub count: u64,
}

/// The executive's histograms.
pub struct Timings {
    /// Actual minus scheduled release, for cycles that slept (comparable
    /// with cyclictest).
    pub wakeup: Latency,
    /// Actual minus scheduled release, every cycle (catch-up cycles too).
    pub release_lag: Latency,
    /// Plant's send of the state to the controller's receipt.
    pub state_to_controller: Latency,
    /// Controller's receipt of the state to its send of the wrench.
    pub controller_compute: Latency,
    /// Controller's send of the wrench to the executive's decision.
    pub wrench_to_apply: Latency,
    /// Actual release to the decision on the applied wrench.
    pub cycle: Latency,
    /// Plant's send of the measured state to the executive's receipt of the
    /// controller's answer: the round trip through the controller.
    pub round_trip: Latency,
}

impl Timings {
    /// Empty histograms.
    #[must_use]
    pub fn new() -> Self {
        Self {
            wakeup: Latency::new(),
            release_lag: Latency::new(),
            state_to_controller: Latency::new(),
            controller_compute: Latency::new(),
            wrench_to_apply: Latency::new(),
            cycle: Latency::new(),
            round_trip: Latency::new(),
        }
    }

    /// The JSON `timing` object.
    #[must_use]
    pub fn summary(&self) -> TimingSummary {
        TimingSummary {
            wakeup: self.wakeup.summary(),
            release_lag: self.release_lag.summary(),
            state_to_controller: self.state_to_controller.summary(),
            controller_compute: self.controller_compute.summary(),
            wrench_to_apply: self.wrench_to_apply.summary(),
            cycle: self.cycle.summary(),
            round_trip: self.round_trip.summary(),
        }
    }
}

impl Default for Timings {
    fn default() -> Self {
        Self::new()
    }
}

/// The `timing` object of `run --json`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct TimingSummary {
    /// Wake-up latency of the cycles that slept.
    pub wakeup: LatencySummary,
    /// Release lag of every cycle.
    pub release_lag: LatencySummary,
    /// State transport to the controller.
    pub state_to_controller: LatencySummary,
    /// Controller computation.
    pub controller_compute: LatencySummary,
    /// Wrench transport and decision.
    pub wrench_to_apply: LatencySummary,
    /// Release to decision.
    pub cycle: LatencySummary,
    /// State send to wrench receipt, through the controller.
    pub round_trip: LatencySummary,
}

/// Miss counts by cause (the `misses` object).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Misses {
    /// Cycles released later than T/2 after their scheduled time.
    pub host_late: u64,
    /// Wake-ups from a sleep later than T/2 (the figure that compares with
    /// cyclictest's late share; `host_late` also counts catch-up cycles).
    pub late_wakeups: u64,
    /// Cycles whose release time had passed before the executive could
    /// sleep: run at once to catch up with the schedule.
    pub catch_up: u64,
    /// No wrench for the cycle by the deadline.
    pub controller_late: u64,
    /// A wrench with a NaN or an infinity.
    pub non_finite: u64,
    /// A wrench outside the saturation limits.
    pub out_of_limit: u64,
    /// Wrenches for an earlier cycle, discarded.
    pub stale: u64,
    /// Wrenches for a later cycle than the current one, discarded.
    pub out_of_order: u64,
    /// Cycles whose applied wrench was the fallback.
    pub fallback_applied: u64,
}

/// What happened.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// Every role is ready; t0 is set.
    Started,
    /// A real-time request was refused (detail in the realtime report).
    PrivilegeMissing,
    /// The controller process exited or was killed.
    ControllerExited,
    /// A new controller process is ready.
    ControllerRespawned,
    /// The plant process exited.
    PlantExited,
    /// The plant did not answer within the supervision timeout.
    PlantUnresponsive,
    /// The fallback wrench replaced the controller's.
    FallbackApplied,
    /// The controller's wrench was refused (non-finite or out of limits).
    WrenchRejected,
    /// The controller's wrench came back after misses.
    ControlResumed,
    /// The run stopped.
    Stopped,
}

impl EventKind {
    /// The name used in the JSON.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Started => "started",
            Self::PrivilegeMissing => "privilege_missing",
            Self::ControllerExited => "controller_exited",
            Self::ControllerRespawned => "controller_respawned",
            Self::PlantExited => "plant_exited",
            Self::PlantUnresponsive => "plant_unresponsive",
            Self::FallbackApplied => "fallback_applied",
            Self::WrenchRejected => "wrench_rejected",
            Self::ControlResumed => "control_resumed",
            Self::Stopped => "stopped",
        }
    }
}

/// One event, with a static detail so recording it never allocates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Event {
    /// The cycle it was noticed in.
    pub cycle: u64,
    /// What.
    pub kind: EventKind,
    /// A short explanation.
    pub detail: &'static str,
}

/// An event as printed.
#[derive(Clone, Debug, Serialize)]
pub struct EventJson {
    /// The cycle.
    pub cycle: u64,
    /// The kind.
    pub kind: &'static str,
    /// The explanation.
    pub detail: String,
}

/// A bounded event list.
pub struct Events {
    list: Vec<Event>,
    dropped: u64,
}

impl Events {
    /// Room for `capacity` events, allocated now.
    #[must_use]
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            list: Vec::with_capacity(capacity),
            dropped: 0,
        }
    }

    /// Records an event, or counts it when the list is full.
    #[inline]
    pub fn push(&mut self, cycle: u64, kind: EventKind, detail: &'static str) {
        if self.list.len() < self.list.capacity() {
            self.list.push(Event {
                cycle,
                kind,
                detail,
            });
        } else {
            self.dropped += 1;
        }
    }

    /// Events recorded.
    #[must_use]
    pub fn list(&self) -> &[Event] {
        &self.list
    }

    /// Events that did not fit.
    #[must_use]
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// True when an event of `kind` was recorded.
    #[must_use]
    pub fn contains(&self, kind: EventKind) -> bool {
        self.list.iter().any(|e| e.kind == kind)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_come_from_what_was_recorded() {
        let mut l = Latency::new();
        for ns in 1..=1000u64 {
            l.record(ns * 1000);
        }
        let s = l.summary();
        assert_eq!(s.count, 1000);
        let p50 = s.p50_us.expect("values");
        assert!((p50 - 500.0).abs() < 1.0, "{p50}");
        assert!(s.max_us.expect("values") >= 999.0);
        assert_eq!(Latency::new().summary().p99_us, None);
    }

    #[test]
    fn a_full_event_list_counts_instead_of_growing() {
        let mut e = Events::with_capacity(2);
        for k in 0..5 {
            e.push(k, EventKind::FallbackApplied, "test");
        }
        assert_eq!(e.list().len(), 2);
        assert_eq!(e.dropped(), 3);
        assert!(e.contains(EventKind::FallbackApplied));
    }
}
