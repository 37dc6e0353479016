//! The executive itself, as a user runs it: `octohil run --json` in real
//! time, and `octohil run --afap --json`, read from their JSON objects
//! into [`RunJson`], typed.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use super::measure::{output_within, MeasureError, PRIORITY};
use super::stats::{median, Figures};

/// The executive in real time at one rate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ExecutiveFigures {
    /// Wake-up latency of the cycles that slept (comparable with
    /// cyclictest's), and the share of them later than T/2.
    #[serde(flatten)]
    pub wakeup: Figures,
    /// State -> controller -> wrench round trip [µs].
    #[serde(skip)]
    pub round_trip: Figures,
    /// Cycles run.
    pub cycles: u64,
    /// Cycles run at once to catch up with the schedule (not in `wakeup`).
    pub catch_up: u64,
    /// Cycles whose wrench missed the deadline.
    pub controller_late: u64,
    /// Records the logger dropped.
    pub logger_dropped: u64,
    /// Every stage's latency, as `run --json`'s `timing` has them.
    pub timing: StageFigures,
    /// The CPU time each process used over the run [s]: what a mode costs.
    pub cpu_time_s: ProcessCpu,
}

/// The latency of each stage of the cycle [µs], under `run --json`'s names.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StageFigures {
    /// Sleep to release.
    pub wakeup: Figures,
    /// Schedule to release.
    pub release_lag: Figures,
    /// Plant's send of the state to the controller's receipt.
    pub state_to_controller: Figures,
    /// The controller's computation.
    pub controller_compute: Figures,
    /// The controller's send to the executive's receipt.
    pub wrench_to_apply: Figures,
    /// Release to the applied wrench, the executive's whole cycle.
    pub cycle: Figures,
    /// State -> controller -> wrench.
    pub round_trip: Figures,
}

/// CPU time per process of one run [s] (`null` when not read).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ProcessCpu {
    /// The executive (its cycle thread, the log writer, the supervisors).
    pub executive: Option<f64>,
    /// The plant.
    pub plant: Option<f64>,
    /// The controller (every generation's summed).
    pub controller: Option<f64>,
}

impl ProcessCpu {
    /// From `run --json`'s `processes`.
    fn of_run(v: &RunJson) -> Self {
        let sum = |role: &str| {
            let times: Option<Vec<f64>> = v
                .processes
                .iter()
                .filter(|p| p.role == role)
                .map(|p| p.cpu_time_s)
                .collect();
            times.filter(|t| !t.is_empty()).map(|t| t.iter().sum())
        };
        Self {
            executive: sum("executive"),
            plant: sum("plant"),
            controller: sum("controller"),
        }
    }
}

/// `octohil run --afap`: the real-time factor (simulated / wall seconds).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AfapFigures {
    /// The median of the runs.
    pub realtime_factor: f64,
    /// Each run's, in order.
    pub runs: Vec<f64>,
    /// Simulated seconds of each run (the default scenario).
    pub simulated_s: f64,
}

/// What the bench reads of `run --json`, typed: the timing and miss
/// objects are the very types `run` writes (`logs::TimingSummary`,
/// `logs::Misses`), and a field missing or renamed is an error naming it,
/// not a zero.
#[derive(Clone, Debug, Deserialize)]
pub struct RunJson {
    /// Cycles run.
    pub cycles: u64,
    /// The scenario's length [s].
    pub duration_s: f64,
    /// The latency percentiles.
    pub timing: logs::TimingSummary,
    /// Miss counts by cause.
    pub misses: logs::Misses,
    /// Log records dropped.
    pub logger_dropped: u64,
    /// Every process of the run.
    pub processes: Vec<ProcessRun>,
    /// Under `--afap`: simulated seconds per wall second, to the log's end.
    #[serde(default)]
    pub realtime_factor_with_log: Option<f64>,
}

/// One process of `run --json`'s `processes`.
#[derive(Clone, Debug, Deserialize)]
pub struct ProcessRun {
    /// `executive`, `plant` or `controller`.
    pub role: String,
    /// Its CPU time [s], `null` when not read.
    pub cpu_time_s: Option<f64>,
}

/// A log file for one spawned run, removed when dropped.
struct TempLog(PathBuf);

impl TempLog {
    fn new(name: &str) -> Self {
        Self(std::env::temp_dir().join(format!("octohil-bench-{}-{name}.mcap", std::process::id())))
    }
}

impl Drop for TempLog {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Runs `exe run --json` with `args` and returns its JSON object. The run's
/// log goes to a temporary file, removed afterwards. A run that stopped
/// early still prints its object; that is read, not refused.
fn run_json(
    exe: &Path,
    args: &[String],
    name: &str,
    timeout: Duration,
) -> Result<RunJson, MeasureError> {
    let log = TempLog::new(name);
    let mut cmd = Command::new(exe);
    cmd.arg("run")
        .arg("--json")
        .args(args)
        .arg("--log")
        .arg(&log.0);
    let what = format!("octohil run {}", args.join(" "));
    let out = output_within(&mut cmd, &what, timeout)?;
    serde_json::from_slice(&out.stdout).map_err(|e| MeasureError::Output {
        what: what.clone(),
        detail: format!(
            "its JSON is not what the bench reads ({e}; exit {}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ),
    })
}

/// Reads the figures of a real-time `run --json` object.
#[must_use]
pub fn from_run_json(v: &RunJson) -> ExecutiveFigures {
    let t = &v.timing;
    let mut wakeup = Figures::from(&t.wakeup);
    // Like cyclictest's: late wake-ups among the wake-ups from a sleep.
    // (Overdue cycles run at once to catch up, where cyclictest skips.)
    let late = v.misses.late_wakeups;
    wakeup.late_share = (wakeup.count > 0).then(|| late as f64 / wakeup.count as f64);
    ExecutiveFigures {
        wakeup,
        round_trip: Figures::from(&t.round_trip),
        cycles: v.cycles,
        catch_up: v.misses.catch_up,
        controller_late: v.misses.controller_late,
        logger_dropped: v.logger_dropped,
        timing: StageFigures {
            wakeup: Figures::from(&t.wakeup),
            release_lag: Figures::from(&t.release_lag),
            state_to_controller: Figures::from(&t.state_to_controller),
            controller_compute: Figures::from(&t.controller_compute),
            wrench_to_apply: Figures::from(&t.wrench_to_apply),
            cycle: Figures::from(&t.cycle),
            round_trip: Figures::from(&t.round_trip),
        },
        cpu_time_s: ProcessCpu::of_run(v),
    }
}

/// How the executive runs in one measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mode {
    /// `--spin-us` (0: sleep to each release).
    pub spin_us: u64,
    /// `--poll-us` (0: every hop on its event).
    pub poll_us: u64,
}

/// The executive in real time at `rate` Hz for `seconds`, its cycle
/// threads at the bench's priority on `cpu` (with polled hops the roles'
/// CPU: the executive takes the next), in `mode`.
pub fn realtime(
    exe: &Path,
    rate: u32,
    seconds: f64,
    cpu: usize,
    mode: Mode,
) -> Result<ExecutiveFigures, MeasureError> {
    let args = [
        "--rate".to_string(),
        rate.to_string(),
        "--duration".to_string(),
        seconds.to_string(),
        "--priority".to_string(),
        PRIORITY.to_string(),
        "--cpu".to_string(),
        cpu.to_string(),
        "--spin-us".to_string(),
        mode.spin_us.to_string(),
        "--poll-us".to_string(),
        mode.poll_us.to_string(),
    ];
    let timeout = Duration::try_from_secs_f64(seconds * 3.0 + 60.0).unwrap_or(Duration::MAX);
    let v = run_json(exe, &args, &format!("{rate}hz"), timeout)?;
    Ok(from_run_json(&v))
}

/// `runs` runs of `octohil run --afap` (the default 20-s scenario): their
/// real-time factors and the median.
pub fn afap(exe: &Path, runs: usize) -> Result<AfapFigures, MeasureError> {
    let mut factors = Vec::with_capacity(runs);
    let mut simulated_s = 0.0;
    let mut last_error = None;
    for i in 0..runs {
        let args = ["--afap".to_string()];
        match run_json(exe, &args, &format!("afap-{i}"), Duration::from_secs(300)) {
            // Timed until the run's log is complete, not to its last cycle.
            Ok(v) => match v.realtime_factor_with_log {
                Some(f) if f.is_finite() && f > 0.0 => {
                    factors.push(f);
                    simulated_s = v.duration_s;
                }
                _ => {
                    last_error = Some(MeasureError::Output {
                        what: "octohil run --afap".to_string(),
                        detail: "no positive `realtime_factor_with_log` in its JSON".to_string(),
                    });
                }
            },
            Err(e) => last_error = Some(e),
        }
    }
    match (median(&factors), last_error) {
        (Some(realtime_factor), _) => Ok(AfapFigures {
            realtime_factor,
            runs: factors,
            simulated_s,
        }),
        (None, Some(e)) => Err(e),
        (None, None) => Err(MeasureError::Output {
            what: "octohil run --afap".to_string(),
            detail: "no run".to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_figures_of_a_run_json_written_by_runs_own_types() {
        let mut timing = logs::Timings::default().summary();
        timing.wakeup.p90_us = Some(12.5);
        timing.wakeup.count = 998;
        timing.round_trip.p50_us = Some(30.0);
        let misses = logs::Misses {
            late_wakeups: 1,
            catch_up: 2,
            ..logs::Misses::default()
        };
        let v = serde_json::json!({
            "cycles": 1000, "duration_s": 1.0, "logger_dropped": 2,
            "timing": timing, "misses": misses,
            "processes": [{"role": "executive", "pid": 1, "cpu_time_s": 0.5},
                          {"role": "controller", "pid": 2, "cpu_time_s": 0.25},
                          {"role": "controller", "pid": 3, "cpu_time_s": 0.25}],
        });
        let run: RunJson = serde_json::from_value(v.clone()).expect("reads");
        let f = from_run_json(&run);
        assert_eq!(f.wakeup.p90_us, Some(12.5));
        assert_eq!(f.wakeup.count, 998);
        assert_eq!(f.wakeup.late_share, Some(1.0 / 998.0));
        assert_eq!(f.round_trip.p50_us, Some(30.0));
        assert_eq!((f.cycles, f.catch_up, f.logger_dropped), (1000, 2, 2));
        assert_eq!(f.cpu_time_s.controller, Some(0.5));
        // A field gone is an error naming it, not a zero.
        let mut gone = v;
        gone.as_object_mut()
            .expect("object")
            .remove("logger_dropped");
        let e = serde_json::from_value::<RunJson>(gone).expect_err("refused");
        assert!(e.to_string().contains("logger_dropped"), "{e}");
    }
}
