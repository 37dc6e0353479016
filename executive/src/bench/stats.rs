//! Percentiles, late shares and ratios: the arithmetic of the bench, with
//! no I/O, so it is tested on fixed inputs.

use serde::Serialize;

/// Percentiles [µs] of one measurement; `None` (JSON `null`) when it had no
/// samples or the figure does not apply (no late share for a round trip).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Figures {
    /// Median [µs].
    pub p50_us: Option<f64>,
    /// 90th percentile [µs].
    pub p90_us: Option<f64>,
    /// 99th percentile [µs].
    pub p99_us: Option<f64>,
    /// Largest [µs].
    pub max_us: Option<f64>,
    /// Share of the samples later than T/2, for wake-ups.
    pub late_share: Option<f64>,
    /// Samples.
    pub count: u64,
}

/// Figures of a histogram of `(µs, count)` buckets (cyclictest's),
/// read into the same instrument as the executive's own timings
/// (`logs::Latency`, HdrHistogram at 3 significant digits), so both sides
/// of a ratio are quantised alike; the late share counts the buckets above
/// `late_above_us`.
#[must_use]
pub fn from_histogram(hist: &[(u64, u64)], late_above_us: Option<u64>) -> Figures {
    let mut latency = logs::Latency::new();
    let mut late = 0u64;
    for &(us, count) in hist {
        if count > 0 {
            latency.record_n(us.saturating_mul(1000), count);
        }
        if late_above_us.is_some_and(|t| us > t) {
            late += count;
        }
    }
    let summary = latency.summary();
    let mut f = Figures::from(&summary);
    f.late_share = late_above_us
        .filter(|_| summary.count > 0)
        .map(|_| late as f64 / summary.count as f64);
    f
}

/// Figures of a latency histogram (the one the executive's own round trip
/// is measured with, so both sides of a ratio use the same instrument); no
/// late share.
impl From<&logs::LatencySummary> for Figures {
    fn from(l: &logs::LatencySummary) -> Self {
        Self {
            p50_us: l.p50_us,
            p90_us: l.p90_us,
            p99_us: l.p99_us,
            max_us: l.max_us,
            late_share: None,
            count: l.count,
        }
    }
}

/// `a / b`, or `None` (JSON `null`) when either is missing or not finite or
/// `b` is zero: a ratio is only printed where it means something, and both
/// figures stay in the raw figures.
#[must_use]
pub fn ratio(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if a.is_finite() && b.is_finite() && b != 0.0 => Some(a / b),
        _ => None,
    }
}

/// The median of `values` (the upper one of an even count), `None` if empty.
#[must_use]
pub fn median(values: &[f64]) -> Option<f64> {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_and_late_share_from_a_histogram() {
        // 100 samples: 50 at 10 us, 40 at 20 us, 9 at 30 us, 1 at 600 us.
        let hist = [(10, 50), (20, 40), (25, 0), (30, 9), (600, 1), (700, 0)];
        let f = from_histogram(&hist, Some(500));
        assert_eq!(f.count, 100);
        // HdrHistogram at 3 significant digits: each within 0.1 % above.
        let near = |v: Option<f64>, want: f64| v.is_some_and(|v| v >= want && v <= want * 1.001);
        assert!(near(f.p50_us, 10.0), "{:?}", f.p50_us);
        assert!(near(f.p90_us, 20.0), "{:?}", f.p90_us);
        assert!(near(f.p99_us, 30.0), "{:?}", f.p99_us);
        assert!(
            near(f.max_us, 600.0),
            "the last non-empty bucket: {:?}",
            f.max_us
        );
        assert_eq!(f.late_share, Some(0.01));
        // The bucket at exactly T/2 is not late.
        let f = from_histogram(&[(500, 1), (501, 1)], Some(500));
        assert_eq!(f.late_share, Some(0.5));
    }

    #[test]
    fn an_empty_histogram_has_no_percentiles() {
        let f = from_histogram(&[(1, 0), (2, 0)], Some(500));
        assert_eq!(f.count, 0);
        assert_eq!(f.p50_us, None);
        assert_eq!(f.max_us, None);
        assert_eq!(f.late_share, None);
        assert_eq!(from_histogram(&[(3, 4)], None).late_share, None);
    }

    #[test]
    fn a_ratio_over_zero_or_nothing_is_null() {
        assert_eq!(ratio(Some(3.0), Some(2.0)), Some(1.5));
        assert_eq!(ratio(Some(0.0), Some(2.0)), Some(0.0));
        assert_eq!(ratio(Some(3.0), Some(0.0)), None);
        assert_eq!(ratio(Some(0.0), Some(0.0)), None);
        assert_eq!(ratio(None, Some(2.0)), None);
        assert_eq!(ratio(Some(3.0), None), None);
        assert_eq!(ratio(Some(f64::NAN), Some(2.0)), None);
        assert_eq!(ratio(Some(1.0), Some(f64::INFINITY)), None);
        let json = serde_json::to_string(&ratio(Some(1.0), Some(0.0))).unwrap_or_default();
        assert_eq!(json, "null");
    }

    #[test]
    fn median_of_a_few_runs() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0]), Some(4.0));
        assert_eq!(median(&[]), None);
    }
}
