//! Tracking metrics of a run (MATH.md D18), the paper's Tables 4-6.
//!
//! One accumulator, fed one cycle at a time, used by `octohil sim` and by the
//! log reader alike, so both report the same numbers to the last bit when fed
//! the same values in the same order. It holds no per-cycle storage: every
//! figure is computed in one pass.
//!
//! - Overshoot (OS): for each body-frame component whose initial error is at
//!   least 5 % of the largest, how far it crosses to the opposite sign; the
//!   largest over the axes [m, or MRP for attitude].
//! - Settling time (ST): the time of the first sample after the last one
//!   whose error norm is outside 2 % (and 5 %) of its initial value; `None`
//!   when a sample in the last 10 % of the run is outside, or the run did not
//!   complete.
//! - Steady-state error (SSE): the mean error norm over the final 2 s.
//! - Variances: population variance of each applied wrench component over the
//!   whole run, and their sum (Table 4's AFV and ATV) and mean.

use serde::Serialize;

/// Running population mean and variance (Welford).
#[derive(Clone, Copy, Debug, Default)]
struct Welford {
    n: u64,
    mean: f64,
    m2: f64,
}

impl Welford {
    fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    fn variance(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.m2 / self.n as f64
        }
    }
}

/// The error-signal part of the metrics, for one 3-vector error.
#[derive(Clone, Copy, Debug)]
struct ErrorTrack {
    initial: [f64; 3],
    initial_norm: f64,
    /// Components whose initial error is at least 5 % of the largest.
    significant: [bool; 3],
    overshoot: [f64; 3],
    last_outside_2pct: Option<u64>,
    last_outside_5pct: Option<u64>,
    tail_sum: f64,
    tail_count: u64,
}

impl ErrorTrack {
    fn new() -> Self {
        Self {
            initial: [0.0; 3],
            initial_norm: 0.0,
            significant: [false; 3],
            overshoot: [0.0; 3],
            last_outside_2pct: None,
            last_outside_5pct: None,
            tail_sum: 0.0,
            tail_count: 0,
        }
    }

    fn push(&mut self, k: u64, x: [f64; 3], in_tail: bool) {
        let norm = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        if k == 0 {
            self.initial = x;
            self.initial_norm = norm;
        }
        if k == 0 {
            let largest = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            self.significant = x.map(|v| largest > 0.0 && v.abs() >= 0.05 * largest);
        }
        for (((x0, xi), best), significant) in self
            .initial
            .iter()
            .zip(x)
            .zip(self.overshoot.iter_mut())
            .zip(self.significant)
        {
            let crossed = -x0.signum() * xi;
            if significant && crossed > *best {
                *best = crossed;
            }
        }
        if norm > 0.02 * self.initial_norm {
            self.last_outside_2pct = Some(k);
        }
        if norm > 0.05 * self.initial_norm {
            self.last_outside_5pct = Some(k);
        }
        if in_tail {
            self.tail_sum += norm;
            self.tail_count += 1;
        }
    }
}

/// Metrics of one error signal (position or attitude) in the JSON's shape.
fn settling(last: Option<u64>, cycles: u64, rate_hz: f64, completed: bool) -> Option<f64> {
    if !completed {
        return None;
    }
    match last {
        None => Some(0.0),
        Some(k) => {
            // Outside anywhere in the last 10 % of the run: never settled.
            if (k as f64) >= 0.9 * cycles as f64 {
                None
            } else {
                Some((k + 1) as f64 / rate_hz)
            }
        }
    }
}

/// Position metrics (Table 4, left half).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PositionMetrics {
    /// Largest crossing to the opposite sign over the axes [m].
    pub overshoot_m: f64,
    /// Settling time into the 2 % band [s]; `null` when it never settles.
    pub settling_time_s: Option<f64>,
    /// Settling time into the 5 % band [s]; `null` when it never settles.
    pub settling_time_5pct_s: Option<f64>,
    /// Mean |r_BD| over the final 2 s [m]; `null` when the run is shorter.
    pub steady_state_error_m: Option<f64>,
    /// Sum of the three force variances (Table 4's AFV) [N²].
    pub force_variance_sum: f64,
    /// Mean of the three force variances [N²].
    pub force_variance_mean: f64,
}

/// Attitude metrics (Table 4, right half), on the relative MRP p_BD.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AttitudeMetrics {
    /// Largest crossing to the opposite sign over the axes [MRP].
    pub overshoot: f64,
    /// Settling time into the 2 % band [s]; `null` when it never settles.
    pub settling_time_s: Option<f64>,
    /// Settling time into the 5 % band [s]; `null` when it never settles.
    pub settling_time_5pct_s: Option<f64>,
    /// Mean |p_BD| over the final 2 s [MRP]; `null` when the run is shorter.
    pub steady_state_error: Option<f64>,
    /// Sum of the three torque variances (Table 4's ATV) [N²·m²].
    pub torque_variance_sum: f64,
    /// Mean of the three torque variances [N²·m²].
    pub torque_variance_mean: f64,
}

/// The tracking metrics of a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Position figures.
    pub position: PositionMetrics,
    /// Attitude figures.
    pub attitude: AttitudeMetrics,
    /// Population variance of f_x, f_y, f_z (Table 5) [N²].
    pub force_variance: [f64; 3],
    /// Population variance of τ_1, τ_2, τ_3 (Table 6) [N²·m²].
    pub torque_variance: [f64; 3],
}

/// Accumulates [`Metrics`] one cycle at a time.
#[derive(Clone, Debug)]
pub struct MetricsAccumulator {
    rate_hz: f64,
    planned_cycles: u64,
    tail_start: u64,
    pushed: u64,
    position: ErrorTrack,
    attitude: ErrorTrack,
    wrench: [Welford; 6],
}

impl MetricsAccumulator {
    /// Length of the window that defines the steady-state error [s].
    pub const STEADY_STATE_WINDOW_S: f64 = 2.0;

    /// For a run of `planned_cycles` cycles at `rate_hz`.
    #[must_use]
    pub fn new(rate_hz: f64, planned_cycles: u64) -> Self {
        let window = (Self::STEADY_STATE_WINDOW_S * rate_hz).round() as u64;
        Self {
            rate_hz,
            planned_cycles,
            tail_start: planned_cycles.saturating_sub(window),
            pushed: 0,
            position: ErrorTrack::new(),
            attitude: ErrorTrack::new(),
            wrench: [Welford::default(); 6],
        }
    }

    /// Cycle `k`'s true relative position r_BD [m] and relative MRP p_BD, both
    /// body frame, and the applied wrench `[f, τ]` [N, N·m]. Cycles must come
    /// in order from 0.
    pub fn push(&mut self, k: u64, r_bd: [f64; 3], p_bd: [f64; 3], wrench: [f64; 6]) {
        let in_tail = k >= self.tail_start;
        self.position.push(k, r_bd, in_tail);
        self.attitude.push(k, p_bd, in_tail);
        for (acc, w) in self.wrench.iter_mut().zip(wrench) {
            acc.push(w);
        }
        self.pushed = k + 1;
    }

    /// Cycles pushed so far.
    #[must_use]
    pub fn cycles(&self) -> u64 {
        self.pushed
    }

    /// The metrics. `completed` is false for a run that stopped early
    /// (diverged or aborted): its settling times are then `None`.
    #[must_use]
    pub fn finish(&self, completed: bool) -> Metrics {
        let n = self.planned_cycles;
        let completed = completed && self.pushed == n;
        let var: [f64; 6] = core::array::from_fn(|i| self.wrench[i].variance());
        let force_variance = [var[0], var[1], var[2]];
        let torque_variance = [var[3], var[4], var[5]];
        let fsum = force_variance.iter().sum::<f64>();
        let tsum = torque_variance.iter().sum::<f64>();
        let mean_tail = |t: &ErrorTrack| {
            (completed && t.tail_count > 0).then(|| t.tail_sum / t.tail_count as f64)
        };
        let max3 = |a: [f64; 3]| a.iter().fold(0.0f64, |m, v| m.max(*v));
        Metrics {
            position: PositionMetrics {
                overshoot_m: max3(self.position.overshoot),
                settling_time_s: settling(
                    self.position.last_outside_2pct,
                    n,
                    self.rate_hz,
                    completed,
                ),
                settling_time_5pct_s: settling(
                    self.position.last_outside_5pct,
                    n,
                    self.rate_hz,
                    completed,
                ),
                steady_state_error_m: mean_tail(&self.position),
                force_variance_sum: fsum,
                force_variance_mean: fsum / 3.0,
            },
            attitude: AttitudeMetrics {
                overshoot: max3(self.attitude.overshoot),
                settling_time_s: settling(
                    self.attitude.last_outside_2pct,
                    n,
                    self.rate_hz,
                    completed,
                ),
                settling_time_5pct_s: settling(
                    self.attitude.last_outside_5pct,
                    n,
                    self.rate_hz,
                    completed,
                ),
                steady_state_error: mean_tail(&self.attitude),
                torque_variance_sum: tsum,
                torque_variance_mean: tsum / 3.0,
            },
            force_variance,
            torque_variance,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(signal: impl Fn(f64) -> [f64; 3], n: u64, rate: f64) -> Metrics {
        let mut m = MetricsAccumulator::new(rate, n);
        for k in 0..n {
            let t = k as f64 / rate;
            m.push(k, signal(t), signal(t), [t, 1.0, 0.0, 0.0, 0.0, 0.0]);
        }
        m.finish(true)
    }

    #[test]
    fn exponential_decay_settles_at_ln50_over_rate() {
        // |x| = e^{-t}: outside 2 % until t = ln 50 = 3.912 s.
        let m = run(|t| [(-t).exp(), 0.0, 0.0], 10_000, 1000.0);
        let st = m.position.settling_time_s.expect("settles");
        assert!((st - 50f64.ln()).abs() < 2e-3, "ST {st}");
        let st5 = m.position.settling_time_5pct_s.expect("settles");
        assert!((st5 - 20f64.ln()).abs() < 2e-3, "ST5 {st5}");
        assert_eq!(m.position.overshoot_m, 0.0);
        let sse = m.position.steady_state_error_m.expect("10 s run");
        assert!(sse > 0.0 && sse < (-8f64).exp());
    }

    #[test]
    fn overshoot_is_the_deepest_crossing() {
        let m = run(|t| [(-t).exp() * (3.0 * t).cos(), 0.0, 0.0], 10_000, 1000.0);
        // First minimum of e^{-t}cos 3t, near t ≈ 0.94: about -0.37.
        assert!(m.position.overshoot_m > 0.3 && m.position.overshoot_m < 0.4);
    }

    #[test]
    fn a_signal_that_never_settles_reports_none() {
        let m = run(|t| [(10.0 * t).sin() + 1.0, 0.0, 0.0], 5_000, 1000.0);
        assert_eq!(m.position.settling_time_s, None);
    }

    #[test]
    fn variance_is_the_population_variance() {
        // f_x = t on a uniform grid of n points: variance (n²-1)/12 · dt².
        let m = run(|_| [1.0, 0.0, 0.0], 1000, 1000.0);
        let expect = (1000.0f64 * 1000.0 - 1.0) / 12.0 * 1e-6;
        assert!((m.force_variance[0] - expect).abs() < 1e-12);
        assert_eq!(m.force_variance[1], 0.0);
        assert_eq!(m.position.force_variance_sum, m.force_variance[0]);
    }

    #[test]
    fn an_incomplete_run_has_no_settling_time() {
        let mut m = MetricsAccumulator::new(1000.0, 100);
        m.push(0, [1.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0; 6]);
        m.push(1, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0; 6]);
        let r = m.finish(false);
        assert_eq!(r.position.settling_time_s, None);
        assert_eq!(r.position.steady_state_error_m, None);
    }
}
