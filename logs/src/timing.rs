//! The executive's per-cycle measurements and what they add up to: latency
//! histograms, miss counts by cause, and the histograms' standard encoding.
//!
//! Owns one rule: the run and the log reader fill the same [`Timings`] and
//! [`Misses`] from the same per-cycle [`CycleTiming`] and [`CycleStatus`], so
//! `octohil report` gives exactly the figures of the run that wrote the log.
//! Recording never allocates: histograms have fixed bounds (1 ns to 60 s, 3
//! significant digits), preallocated, and a value out of range is clamped.
//! Nothing here reads a clock.

use base64::Engine as _;
use hdrhistogram::serialization::{Serializer as _, V2DeflateSerializer};
use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};

/// Largest value a histogram holds [ns].
pub const HIGHEST_NS: u64 = 60_000_000_000;

/// What the executive measured of one cycle [ns]; `None` where the cycle
/// had nothing to measure (no sleep, no wrench, or `sim`); absent from the
/// JSON then.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CycleTiming {
    /// Actual minus scheduled release, when the executive slept to it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wakeup_ns: Option<u64>,
    /// Actual minus scheduled release (real time only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub release_lag_ns: Option<u64>,
    /// Plant's send of the state to the controller's receipt.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state_to_controller_ns: Option<u64>,
    /// The controller's computation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_compute_ns: Option<u64>,
    /// Controller's send of the wrench to the executive's decision.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrench_to_apply_ns: Option<u64>,
    /// Actual release to the decision on the applied wrench.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cycle_ns: Option<u64>,
    /// Plant's send of the measured state to the wrench's receipt.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub round_trip_ns: Option<u64>,
    /// Over a flight-board link: the link's round trip without the board's
    /// own time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_round_trip_ns: Option<u64>,
    /// Over a flight-board link: board clock minus host clock.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_offset_ns: Option<i64>,
    /// Over a plant board's link: its round trip without the board's time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant_link_round_trip_ns: Option<u64>,
    /// Over a plant board's link: board clock minus host clock.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant_link_offset_ns: Option<i64>,
}

/// What went wrong in one cycle, by cause.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CycleStatus {
    /// Released later than T/2 after its scheduled time.
    pub host_late: bool,
    /// Woke from its sleep later than T/2.
    pub late_wakeup: bool,
    /// Its release time had passed before the executive could sleep.
    pub catch_up: bool,
    /// No wrench by the deadline.
    pub controller_late: bool,
    /// The wrench had a NaN or an infinity.
    pub non_finite: bool,
    /// The wrench was outside the saturation limits.
    pub out_of_limit: bool,
    /// Wrenches for earlier cycles discarded while waiting.
    pub stale: u32,
    /// Wrenches for later cycles discarded while waiting.
    pub out_of_order: u32,
    /// The applied wrench is the executive's fallback.
    pub fallback: bool,
    /// Frames or answers the flight-board link threw away this cycle.
    #[serde(default)]
    pub link_rejected: u32,
}

/// One latency histogram.
#[derive(Clone, Debug)]
pub struct Latency {
    hist: Histogram<u64>,
}

impl Latency {
    /// An empty histogram (allocates its buckets now).
    #[must_use]
    pub fn new() -> Self {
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

    /// Records `n` values of `ns` at once (a histogram read from another
    /// tool, bucket by bucket); clamped into the histogram's range.
    #[inline]
    pub fn record_n(&mut self, ns: u64, n: u64) {
        self.hist.saturating_record_n(ns.clamp(1, HIGHEST_NS), n);
    }

    /// Records `ns` when there is one.
    #[inline]
    pub fn record_some(&mut self, ns: Option<u64>) {
        if let Some(v) = ns {
            self.record(v);
        }
    }

    /// The percentiles printed at the end of a run.
    #[must_use]
    pub fn summary(&self) -> LatencySummary {
        let h = &self.hist;
        let us = |ns: u64| ns as f64 / 1000.0;
        let count = h.len();
        let q = |p: f64| (count > 0).then(|| us(h.value_at_quantile(p)));
        LatencySummary {
            p50_us: q(0.5),
            p90_us: q(0.9),
            p99_us: q(0.99),
            p999_us: q(0.999),
            max_us: (count > 0).then(|| us(h.max())),
            count,
        }
    }

    /// The histogram itself.
    #[must_use]
    pub fn histogram(&self) -> &Histogram<u64> {
        &self.hist
    }

    /// The histogram in HdrHistogram's interchange form: V2 encoding,
    /// deflate-compressed, base64 (what `HistogramLogProcessor` and the other
    /// HdrHistogram tools read).
    pub fn to_base64_v2(
        &self,
    ) -> Result<String, hdrhistogram::serialization::V2DeflateSerializeError> {
        let mut bytes = Vec::new();
        V2DeflateSerializer::new().serialize(&self.hist, &mut bytes)?;
        Ok(base64::engine::general_purpose::STANDARD.encode(bytes))
    }
}

impl Latency {
    /// The histogram as an HdrHistogram interval log (format 1.3, the form
    /// `HistogramLogProcessor` reads): one interval, tagged, values in ns,
    /// the interval's max in ms as that tool's default unit ratio expects.
    pub fn to_hlog(
        &self,
        tag: &str,
        start_unix_s: f64,
        length_s: f64,
    ) -> Result<String, hdrhistogram::serialization::V2DeflateSerializeError> {
        let max_ms = self.hist.max() as f64 / 1e6;
        Ok(format!(
            "#[Histogram log format version 1.3]\n\
             #[StartTime: {start_unix_s:.3} (seconds since epoch)]\n\
             #[octohil {tag}: values in nanoseconds]\n\
             \"StartTimestamp\",\"Interval_Length\",\"Interval_Max\",\"Interval_Compressed_Histogram\"\n\
             Tag={tag},0.000,{length_s:.3},{max_ms:.6},{}\n",
            self.to_base64_v2()?
        ))
    }
}

impl Default for Latency {
    fn default() -> Self {
        Self::new()
    }
}

/// Percentiles of one histogram [µs]; `null` when nothing was recorded.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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

/// The executive's histograms, one per quantity of [`CycleTiming`].
#[derive(Clone, Debug, Default)]
pub struct Timings {
    /// Wake-up latency of the cycles that slept (comparable with cyclictest).
    pub wakeup: Latency,
    /// Release lag of every cycle (catch-up cycles too).
    pub release_lag: Latency,
    /// State transport to the controller.
    pub state_to_controller: Latency,
    /// Controller computation.
    pub controller_compute: Latency,
    /// Wrench transport and decision.
    pub wrench_to_apply: Latency,
    /// Release to decision.
    pub cycle: Latency,
    /// State send to wrench receipt, through the controller.
    pub round_trip: Latency,
    /// Over a flight-board link: the link's own round trip.
    pub link_round_trip: Latency,
    /// Over a plant board's link: its round trip.
    pub plant_link_round_trip: Latency,
}

impl Timings {
    /// Empty histograms.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one cycle's measurements.
    #[inline]
    pub fn record(&mut self, t: &CycleTiming) {
        self.wakeup.record_some(t.wakeup_ns);
        self.release_lag.record_some(t.release_lag_ns);
        self.state_to_controller
            .record_some(t.state_to_controller_ns);
        self.controller_compute.record_some(t.controller_compute_ns);
        self.wrench_to_apply.record_some(t.wrench_to_apply_ns);
        self.cycle.record_some(t.cycle_ns);
        self.round_trip.record_some(t.round_trip_ns);
        self.link_round_trip.record_some(t.link_round_trip_ns);
        self.plant_link_round_trip
            .record_some(t.plant_link_round_trip_ns);
    }

    /// Each histogram with its name (the keys of the `timing` object).
    #[must_use]
    pub fn named(&self) -> [(&'static str, &Latency); 9] {
        [
            ("wakeup", &self.wakeup),
            ("release_lag", &self.release_lag),
            ("state_to_controller", &self.state_to_controller),
            ("controller_compute", &self.controller_compute),
            ("wrench_to_apply", &self.wrench_to_apply),
            ("cycle", &self.cycle),
            ("round_trip", &self.round_trip),
            ("link_round_trip", &self.link_round_trip),
            ("plant_link_round_trip", &self.plant_link_round_trip),
        ]
    }

    /// One HdrHistogram interval log per histogram that holds values, as
    /// attachments `timing/<name>.hlog`.
    #[must_use]
    pub fn attachments(&self, start_unix_s: f64, length_s: f64) -> Vec<crate::LogAttachment> {
        self.named()
            .into_iter()
            .filter(|(_, l)| !l.histogram().is_empty())
            .filter_map(|(name, l)| {
                let text = l.to_hlog(name, start_unix_s, length_s).ok()?;
                Some(crate::LogAttachment {
                    name: format!("timing/{name}.hlog"),
                    media_type: "text/plain".to_string(),
                    data: text.into_bytes(),
                })
            })
            .collect()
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
            link_round_trip: self.link_round_trip.summary(),
            plant_link_round_trip: self.plant_link_round_trip.summary(),
        }
    }
}

/// The `timing` object of `run --json` and `report --json`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
    /// Over a flight-board link: the link's own round trip (count 0
    /// without a link).
    #[serde(default = "LatencySummary::empty")]
    pub link_round_trip: LatencySummary,
    /// Over a plant board's link: its round trip (count 0 without one).
    #[serde(default = "LatencySummary::empty")]
    pub plant_link_round_trip: LatencySummary,
}

impl LatencySummary {
    /// Nothing recorded.
    #[must_use]
    pub fn empty() -> Self {
        Latency::new().summary()
    }
}

/// Miss counts by cause (the `misses` object).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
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
    /// Frames or answers a flight-board link threw away (by cause in the
    /// run's `link` object).
    #[serde(default)]
    pub link_rejected: u64,
}

impl Misses {
    /// Adds one cycle's status.
    #[inline]
    pub fn add(&mut self, s: &CycleStatus) {
        self.host_late += u64::from(s.host_late);
        self.late_wakeups += u64::from(s.late_wakeup);
        self.catch_up += u64::from(s.catch_up);
        self.controller_late += u64::from(s.controller_late);
        self.non_finite += u64::from(s.non_finite);
        self.out_of_limit += u64::from(s.out_of_limit);
        self.stale += u64::from(s.stale);
        self.out_of_order += u64::from(s.out_of_order);
        self.fallback_applied += u64::from(s.fallback);
        self.link_rejected += u64::from(s.link_rejected);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hdrhistogram::serialization::Deserializer;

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

    /// A histogram's base64 V2 deflate form read back by HdrHistogram's
    /// own deserializer, not ours.
    fn decoded(b64: &str) -> Histogram<u64> {
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(b64)
            .expect("base64");
        Deserializer::new()
            .deserialize(&mut bytes.as_slice())
            .expect("V2 deflate")
    }

    #[test]
    fn the_base64_form_decodes_to_the_same_histogram() {
        let mut l = Latency::new();
        for ns in [1u64, 7, 1_000, 25_000, 25_001, 3_000_000, HIGHEST_NS * 2] {
            l.record(ns);
        }
        let text = l.to_base64_v2().expect("encodes");
        // HdrHistogram's compressed V2 form starts with the cookie 0x1c849304,
        // which base64 renders as "HISTF".
        assert!(text.starts_with("HISTF"), "{}", &text[..8]);
        assert_eq!(&decoded(&text), l.histogram());
    }

    #[test]
    fn the_interval_log_carries_the_histogram() {
        let mut t = Timings::new();
        for ns in 1..=500u64 {
            t.wakeup.record(ns * 101);
        }
        let files = t.attachments(1.7e9, 20.0);
        assert_eq!(files.len(), 1, "only the histogram with values");
        assert_eq!(files[0].name, "timing/wakeup.hlog");
        let text = String::from_utf8(files[0].data.clone()).expect("text");
        assert!(text.starts_with("#[Histogram log format version 1.3]"));
        let line = text.lines().last().expect("an interval line");
        assert!(line.starts_with("Tag=wakeup,0.000,20.000,"), "{line}");
        let b64 = line.rsplit(',').next().expect("payload");
        assert_eq!(&decoded(b64), t.wakeup.histogram());
    }

    #[test]
    fn misses_add_up_by_cause() {
        let mut m = Misses::default();
        let late = CycleStatus {
            controller_late: true,
            fallback: true,
            stale: 2,
            ..CycleStatus::default()
        };
        m.add(&late);
        m.add(&late);
        m.add(&CycleStatus::default());
        assert_eq!(m.controller_late, 2);
        assert_eq!(m.fallback_applied, 2);
        assert_eq!(m.stale, 4);
        assert_eq!(m.host_late, 0);
    }

    #[test]
    fn unmeasured_quantities_stay_empty() {
        let mut t = Timings::new();
        t.record(&CycleTiming {
            cycle_ns: Some(5_000),
            ..CycleTiming::default()
        });
        let s = t.summary();
        assert_eq!(s.cycle.count, 1);
        assert_eq!(s.wakeup.count, 0);
        assert_eq!(s.round_trip.p50_us, None);
    }
}
