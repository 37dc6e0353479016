//! What a run prints and writes: the JSON object, the readable table, the
//! per-cycle CSV trace.
//!
//! Owns the output formats (a public interface: people script against the
//! JSON keys and the CSV columns, so keys are only ever added). It computes
//! nothing about the run itself.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use logs::Metrics;
use serde::Serialize;

use crate::config::Scenario;
use crate::cycle::{CycleRecord, Outcome, RunResult};

/// Rotor figures in the JSON.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct RotorJson {
    /// Cycles whose wrench the rotors could not make.
    pub infeasible_cycles: u64,
    /// Highest rotor speed asked for [rad/s].
    pub max_rotor_speed_radps: f64,
}

/// The `sim --json` object.
#[derive(Clone, Debug, Serialize)]
pub struct SimReport {
    /// `fdsm`, `lsm`, `fsm` or `pd`.
    pub controller: &'static str,
    /// `off`, `default` or `x10`.
    pub noise: &'static str,
    /// The noise seed used.
    pub seed: u64,
    /// How the plant and the controller carried the pose: `twistor`,
    /// `dual-quaternion` or `newton-euler`.
    pub formulation: &'static str,
    /// Cycles recorded (equal to `planned_cycles` when completed).
    pub cycles: u64,
    /// Cycles the run was to have.
    pub planned_cycles: u64,
    /// Rate [Hz].
    pub rate_hz: f64,
    /// Planned duration [s].
    pub duration_s: f64,
    /// `completed`, `diverged` or (`run` only) `stopped`.
    pub outcome: &'static str,
    /// The first cycle that could not run, when diverged.
    pub diverged_at_cycle: Option<u64>,
    /// Why it diverged.
    pub divergence_reason: Option<String>,
    /// The metrics: `position`, `attitude`, `force_variance`, `torque_variance`.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// Rotor figures.
    pub rotors: RotorJson,
    /// Wall-clock time of the loop [s] (not deterministic).
    pub wall_time_s: f64,
    /// Simulated seconds per wall-clock second.
    pub realtime_factor: f64,
    /// The MCAP log written, if any.
    pub log: Option<String>,
    /// Peak resident memory of this process [KiB] (for `run`, the
    /// executive's own, not the roles'); absent where the OS does not say.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_rss_kib: Option<u64>,
}

impl SimReport {
    /// The report of `result`, run from `scenario` in `wall_time_s`.
    #[must_use]
    pub fn new(scenario: &Scenario, result: &RunResult, wall_time_s: f64) -> Self {
        let (outcome, cycle, reason) = match result.outcome {
            Outcome::Completed => ("completed", None, None),
            Outcome::Diverged { cycle, why } => ("diverged", Some(cycle), Some(why.reason())),
            Outcome::Stopped { .. } => ("stopped", None, None),
        };
        let simulated = result.cycles_run as f64 / scenario.rate_hz;
        Self {
            controller: scenario.law.as_str(),
            noise: scenario.noise_preset.as_str(),
            seed: scenario.seed,
            formulation: scenario.formulation.as_str(),
            cycles: result.cycles_run,
            planned_cycles: scenario.cycles,
            rate_hz: scenario.rate_hz,
            duration_s: scenario.duration_s(),
            outcome,
            diverged_at_cycle: cycle,
            divergence_reason: reason,
            metrics: result.metrics,
            rotors: RotorJson {
                infeasible_cycles: result.rotors.infeasible_cycles,
                max_rotor_speed_radps: result.rotors.max_rotor_speed_radps,
            },
            wall_time_s,
            realtime_factor: if wall_time_s > 0.0 {
                simulated / wall_time_s
            } else {
                0.0
            },
            log: None,
            peak_rss_kib: None,
        }
    }

    /// One line of JSON.
    pub fn to_json(&self) -> serde_json::Result<String> {
        serde_json::to_string(self)
    }

    /// The readable table.
    #[must_use]
    pub fn to_table(&self) -> String {
        let m = &self.metrics;
        let opt = |x: Option<f64>, unit: &str| match x {
            Some(v) => format!("{v:.4} {unit}"),
            None => "N/A".to_string(),
        };
        let opt_e = |x: Option<f64>, unit: &str| match x {
            Some(v) => format!("{v:.3e} {unit}"),
            None => "N/A".to_string(),
        };
        let mut o = String::new();
        let _ = writeln!(
            o,
            "octohil sim: {} | noise {} (seed {}) | {} plant | {} cycles at {} Hz ({} s) | {}",
            self.controller,
            self.noise,
            self.seed,
            self.formulation,
            self.cycles,
            self.rate_hz,
            self.duration_s,
            self.outcome
        );
        if let (Some(c), Some(r)) = (self.diverged_at_cycle, &self.divergence_reason) {
            let _ = writeln!(o, "diverged at cycle {c}: {r}");
        }
        let _ = writeln!(o, "{:<26}{:>18}{:>18}", "", "position", "attitude (MRP)");
        let row = |o: &mut String, name: &str, a: String, b: String| {
            let _ = writeln!(o, "{name:<26}{a:>18}{b:>18}");
        };
        row(
            &mut o,
            "overshoot",
            format!("{:.4} m", m.position.overshoot_m),
            format!("{:.4}", m.attitude.overshoot),
        );
        row(
            &mut o,
            "settling time (2 %)",
            opt(m.position.settling_time_s, "s"),
            opt(m.attitude.settling_time_s, "s"),
        );
        row(
            &mut o,
            "settling time (5 %)",
            opt(m.position.settling_time_5pct_s, "s"),
            opt(m.attitude.settling_time_5pct_s, "s"),
        );
        row(
            &mut o,
            "steady-state error",
            opt_e(m.position.steady_state_error_m, "m"),
            opt_e(m.attitude.steady_state_error, ""),
        );
        row(
            &mut o,
            "variance sum (AFV/ATV)",
            format!("{:.4} N²", m.position.force_variance_sum),
            format!("{:.4e} N²m²", m.attitude.torque_variance_sum),
        );
        let _ = writeln!(
            o,
            "force variance  [N²]     fx {:.4}  fy {:.4}  fz {:.4}",
            m.force_variance[0], m.force_variance[1], m.force_variance[2]
        );
        let _ = writeln!(
            o,
            "torque variance [N²m²]   t1 {:.4e}  t2 {:.4e}  t3 {:.4e}",
            m.torque_variance[0], m.torque_variance[1], m.torque_variance[2]
        );
        let _ = writeln!(
            o,
            "rotors: {} infeasible cycles, highest speed {:.1} rad/s",
            self.rotors.infeasible_cycles, self.rotors.max_rotor_speed_radps
        );
        let _ = writeln!(
            o,
            "wall time {:.4} s ({:.0}x real time)",
            self.wall_time_s, self.realtime_factor
        );
        o
    }
}

/// The CSV columns of `--trace`, in order.
pub const TRACE_HEADER: &str = "t,rx,ry,rz,px,py,pz,fx,fy,fz,tx,ty,tz";

/// Writes the per-cycle CSV trace; remembers the first I/O error so the loop
/// never has to handle one.
pub struct TraceWriter {
    out: BufWriter<File>,
    line: String,
    error: Option<std::io::Error>,
}

impl TraceWriter {
    /// Creates the file and writes the header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut out = BufWriter::with_capacity(1 << 20, File::create(path)?);
        writeln!(out, "{TRACE_HEADER}")?;
        Ok(Self {
            out,
            line: String::with_capacity(512),
            error: None,
        })
    }

    /// One row: t, r_BD, p_BD, f, τ, every float as `{:.16e}`.
    pub fn write(&mut self, c: &CycleRecord) {
        if self.error.is_some() {
            return;
        }
        self.line.clear();
        let w = c.command.wrench.to_array();
        let values = [
            c.t,
            c.position_error.x,
            c.position_error.y,
            c.position_error.z,
            c.attitude_error.x,
            c.attitude_error.y,
            c.attitude_error.z,
            w[0],
            w[1],
            w[2],
            w[3],
            w[4],
            w[5],
        ];
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            let _ = write!(self.line, "{v:.16e}");
        }
        self.line.push('\n');
        if let Err(e) = self.out.write_all(self.line.as_bytes()) {
            self.error = Some(e);
        }
    }

    /// Flushes; returns the first error met while writing, if any.
    pub fn finish(mut self) -> std::io::Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()
    }
}
