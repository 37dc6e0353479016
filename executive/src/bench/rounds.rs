//! Interleaved rounds: cyclictest and the executive (and the executive with
//! the spinning release) alternate in short rounds, so that the host's drift
//! over a bench falls on both sides of each ratio alike; each ratio is then
//! the median over the rounds, with its min-max spread.
//!
//! One round at each rate is cyclictest, the executive, and (1 kHz only)
//! the executive with `--spin-us` [`SPIN_US`]; odd rounds run them in the
//! reverse order, so no side always goes first. The figures kept beside the
//! ratios are those of the median round (by the 1 kHz wake-up p50 ratio).
//! Pure arithmetic over what [`super::measure`]'s steps measured.

use serde::Serialize;

use super::executive::ExecutiveFigures;
use super::stats::{median, ratio, Figures};

/// The spin window of the spinning executive [µs] (BENCHMARKS.md, "Issue
/// 14, first step": release error p99 1.6 µs for 7 % of a CPU at 1 kHz).
pub const SPIN_US: u64 = 100;

/// The polled hops' window of the polled executive [µs]: wider than the
/// plant's and the controller's work and the hops between them (about
/// 10 µs here), so the answers come inside it, at 5 % of the period.
pub const POLL_US: u64 = 50;

/// The default number of rounds: the spread of five is stated honestly
/// and the default bench stays near two and a half minutes here.
pub const DEFAULT_ROUNDS: usize = 5;

/// Executive over reference, wake-up percentiles and late share.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct WakeupRatios {
    /// Wake-up p50, executive / cyclictest.
    pub wakeup_p50: Option<f64>,
    /// Wake-up p90, executive / cyclictest.
    pub wakeup_p90: Option<f64>,
    /// Wake-up p99, executive / cyclictest.
    pub wakeup_p99: Option<f64>,
    /// Share of wake-ups later than T/2, executive / cyclictest.
    pub late_share: Option<f64>,
}

impl WakeupRatios {
    /// The executive's figures over the reference's.
    #[must_use]
    pub fn new(exec: Option<&ExecutiveFigures>, ct: Option<&Figures>) -> Self {
        let e = exec.map(|e| e.wakeup);
        let r = |f: fn(&Figures) -> Option<f64>| ratio(e.as_ref().and_then(f), ct.and_then(f));
        Self {
            wakeup_p50: r(|f| f.p50_us),
            wakeup_p90: r(|f| f.p90_us),
            wakeup_p99: r(|f| f.p99_us),
            late_share: r(|f| f.late_share),
        }
    }
}

/// What one round measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Round {
    /// cyclictest at 1 kHz.
    pub cyclictest_1000hz: Option<Figures>,
    /// The executive at 1 kHz.
    pub executive_1000hz: Option<ExecutiveFigures>,
    /// The executive at 1 kHz with the spinning release.
    pub executive_spin_1000hz: Option<ExecutiveFigures>,
    /// The executive at 1 kHz with the spinning release and polled hops.
    pub executive_polled_1000hz: Option<ExecutiveFigures>,
    /// cyclictest at 10 kHz.
    pub cyclictest_10000hz: Option<Figures>,
    /// The executive at 10 kHz.
    pub executive_10000hz: Option<ExecutiveFigures>,
}

/// One round's ratios.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct RoundRatios {
    /// Executive over cyclictest at 1 kHz.
    pub ratios: WakeupRatios,
    /// The spinning executive over cyclictest at 1 kHz.
    pub ratios_spin: WakeupRatios,
    /// Executive over cyclictest at 10 kHz.
    pub ratios_10000hz: WakeupRatios,
    /// The executive's round trip p50 at 1 kHz [µs].
    pub round_trip_p50_us: Option<f64>,
    /// Its p99 [µs].
    pub round_trip_p99_us: Option<f64>,
}

impl Round {
    /// This round's ratios.
    #[must_use]
    pub fn ratios(&self) -> RoundRatios {
        let rt = self.executive_1000hz.map(|e| e.round_trip);
        RoundRatios {
            ratios: WakeupRatios::new(
                self.executive_1000hz.as_ref(),
                self.cyclictest_1000hz.as_ref(),
            ),
            ratios_spin: WakeupRatios::new(
                self.executive_spin_1000hz.as_ref(),
                self.cyclictest_1000hz.as_ref(),
            ),
            ratios_10000hz: WakeupRatios::new(
                self.executive_10000hz.as_ref(),
                self.cyclictest_10000hz.as_ref(),
            ),
            round_trip_p50_us: rt.and_then(|f| f.p50_us),
            round_trip_p99_us: rt.and_then(|f| f.p99_us),
        }
    }
}

/// The least and the greatest of a ratio over the rounds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    /// Per key, the least.
    pub min: WakeupRatios,
    /// Per key, the greatest.
    pub max: WakeupRatios,
}

/// Medians and spreads of one kind of ratio over the rounds.
#[must_use]
pub fn summarise(each: &[WakeupRatios]) -> (WakeupRatios, Spread) {
    let pick = |key: fn(&WakeupRatios) -> Option<f64>, f: fn(&[f64]) -> Option<f64>| {
        let v: Vec<f64> = each.iter().filter_map(key).collect();
        f(&v)
    };
    let least = |v: &[f64]| v.iter().copied().reduce(f64::min);
    let most = |v: &[f64]| v.iter().copied().reduce(f64::max);
    let with = |f: fn(&[f64]) -> Option<f64>| WakeupRatios {
        wakeup_p50: pick(|r| r.wakeup_p50, f),
        wakeup_p90: pick(|r| r.wakeup_p90, f),
        wakeup_p99: pick(|r| r.wakeup_p99, f),
        late_share: pick(|r| r.late_share, f),
    };
    (
        with(median),
        Spread {
            min: with(least),
            max: with(most),
        },
    )
}

/// The median of the rounds' executive round trips over `raw` (p50, p99).
#[must_use]
pub fn round_trip_ratios(
    each: &[RoundRatios],
    raw: Option<&Figures>,
) -> (Option<f64>, Option<f64>) {
    let m = |key: fn(&RoundRatios) -> Option<f64>| {
        let v: Vec<f64> = each.iter().filter_map(key).collect();
        median(&v)
    };
    (
        ratio(m(|r| r.round_trip_p50_us), raw.and_then(|f| f.p50_us)),
        ratio(m(|r| r.round_trip_p99_us), raw.and_then(|f| f.p99_us)),
    )
}

/// The round whose 1 kHz wake-up p50 ratio is the median (the first round
/// when none has one).
#[must_use]
pub fn median_round(rounds: &[Round]) -> Option<&Round> {
    let mut keyed: Vec<(f64, usize)> = rounds
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.ratios().ratios.wakeup_p50.map(|x| (x, i)))
        .collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
    match keyed.get(keyed.len() / 2) {
        Some(&(_, i)) => rounds.get(i),
        None => rounds.first(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(p50: f64) -> WakeupRatios {
        WakeupRatios {
            wakeup_p50: Some(p50),
            wakeup_p90: Some(2.0 * p50),
            wakeup_p99: None,
            late_share: Some(1.0),
        }
    }

    #[test]
    fn medians_and_spreads_per_key() {
        let (m, s) = summarise(&[r(1.3), r(0.9), r(1.1), r(1.0), r(1.2)]);
        assert_eq!(m.wakeup_p50, Some(1.1));
        assert_eq!(m.wakeup_p90, Some(2.2));
        assert_eq!((s.min.wakeup_p50, s.max.wakeup_p50), (Some(0.9), Some(1.3)));
        assert_eq!(m.wakeup_p99, None, "no round had it");
        assert_eq!(s.min.late_share, Some(1.0));
    }

    #[test]
    fn a_round_without_figures_does_not_move_the_median() {
        let (m, _) = summarise(&[r(1.0), WakeupRatios::default(), r(3.0), r(2.0)]);
        assert_eq!(m.wakeup_p50, Some(2.0));
    }
}
