//! What a run prints and writes: the report of a finished run (one type,
//! whether the run ran here or was read back from its log), its readable
//! table, the per-cycle CSV trace.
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
use crate::cycle::{CycleRecord, Outcome, RotorSummary, RunResult};
use crate::table::{Column, Table};

/// What ran: the keys every report of a finished run has, whatever ran it
/// (`sim`, `run`) or read it back (`report`).
#[derive(Clone, Debug, Serialize)]
pub struct RunHeader {
    /// `fdsm`, `lsm`, `fsm` or `pd`.
    pub controller: String,
    /// `off`, `default` or `x10`.
    pub noise: String,
    /// The noise seed used.
    pub seed: u64,
    /// How the plant and the controller carried the pose: `twistor`,
    /// `dual-quaternion` or `newton-euler`.
    pub formulation: String,
    /// `paper` (the desired pose of eqs. 49-50) or `free` (free flight: a
    /// board flies, and the tracking figures are null).
    pub scenario: String,
    /// Cycles recorded (equal to `planned_cycles` when completed).
    pub cycles: u64,
    /// Cycles the run was to have.
    pub planned_cycles: u64,
    /// Rate [Hz].
    pub rate_hz: f64,
    /// Planned duration [s].
    pub duration_s: f64,
}

/// What a run that just ran adds: how it ended, its rotors, its time.
#[derive(Clone, Debug, Serialize)]
pub struct Ran {
    /// `completed`, `diverged` or (`run` only) `stopped`.
    pub outcome: &'static str,
    /// The first cycle that could not run, when diverged.
    pub diverged_at_cycle: Option<u64>,
    /// Why it diverged.
    pub divergence_reason: Option<String>,
    /// Rotor figures.
    pub rotors: RotorSummary,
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
    /// The fault schedule and the cycles each fault covered (absent
    /// without faults).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultJson>,
}

/// One fault of `faults`: when it was to act and the cycles it did.
#[derive(Clone, Debug, Default, Serialize)]
pub struct FaultJson {
    /// `rotor` or `wind`.
    pub kind: &'static str,
    /// When it starts [s].
    pub at_s: f64,
    /// When it ends [s]; null: at the end of the run.
    pub until_s: Option<f64>,
    /// The first cycle it acted on; null if the run ended before.
    pub started_cycle: Option<u64>,
    /// The first cycle it no longer acted on; null if it acted to the end.
    pub ended_cycle: Option<u64>,
    /// `rotor`: the model rotor, 1-8.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotor: Option<usize>,
    /// `rotor`: its share of the thrust.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<f64>,
    /// `wind`: the steady wind, inertial [m/s].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity_mps: Option<[f64; 3]>,
    /// `wind`: the turbulence's severity, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turbulence: Option<&'static str>,
    /// `sensor`: which.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor: Option<&'static str>,
    /// `sensor`: bias, noise, freeze or loss.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mode: Option<&'static str>,
    /// `sensor`: the bias or sigma.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    /// `link`: the link cut or slowed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<&'static str>,
    /// `link`: the delay added [ms]; absent for an outage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delay_ms: Option<f64>,
}

impl FaultJson {
    /// Each fault of `faults` in a run that ran `cycles` cycles.
    #[must_use]
    pub fn of(faults: &[crate::config::Fault], cycles: u64) -> Vec<Self> {
        use crate::config::{FaultEffect, SensorMode, TurbulenceName};
        faults
            .iter()
            .map(|f| {
                let mut j = Self {
                    kind: f.kind(),
                    at_s: f.at_s,
                    until_s: f.until_s,
                    started_cycle: (f.started_cycle < cycles).then_some(f.started_cycle),
                    ended_cycle: f
                        .ended_cycle
                        .filter(|&e| e < cycles && f.started_cycle < cycles),
                    ..Self::default()
                };
                match f.effect {
                    FaultEffect::Rotor { rotor, efficiency } => {
                        (j.rotor, j.efficiency) = (Some(rotor + 1), Some(efficiency));
                    }
                    FaultEffect::Wind {
                        velocity: v,
                        turbulence,
                    } => {
                        j.velocity_mps = Some([v.x, v.y, v.z]);
                        j.turbulence = turbulence.map(|s| TurbulenceName::from(s).as_str());
                    }
                    FaultEffect::Sensor {
                        sensor,
                        mode,
                        value,
                    } => {
                        (j.sensor, j.mode) = (Some(sensor.as_str()), Some(mode.as_str()));
                        j.value =
                            matches!(mode, SensorMode::Bias | SensorMode::Noise).then_some(value);
                    }
                    FaultEffect::ControllerLinkOutage => j.link = Some("controller"),
                    FaultEffect::ControllerLinkDelay { delay_ns } => {
                        j.link = Some("controller");
                        j.delay_ms = Some(delay_ns as f64 / 1e6);
                    }
                }
                j
            })
            .collect()
    }
}

/// What a run read back from its log adds: how it ran, whether the file is
/// whole, and (for logs of `run`) the timing, misses and events.
#[derive(Clone, Debug, Serialize)]
pub struct ReadBack {
    /// `sim`, `realtime` or `afap`.
    pub mode: String,
    /// False when the file ends early (a killed run).
    pub complete_file: bool,
    /// `run --json`'s `timing`, refilled from the per-cycle timings.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<logs::TimingSummary>,
    /// `run --json`'s `misses`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub misses: Option<logs::Misses>,
    /// What happened.
    pub events: Vec<logs::EventRecord>,
    /// The file read.
    pub log: String,
}

/// Where a report's facts beyond the header and the metrics come from.
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum Source {
    /// The run just ran here.
    Ran(Ran),
    /// The run was read back from its log (boxed: the larger of the two).
    ReadBack(Box<ReadBack>),
}

/// The report of a finished run: the `sim --json` object, the body of
/// `run --json` and the object of `report --json`.
#[derive(Clone, Debug, Serialize)]
pub struct RunReport {
    /// What ran.
    #[serde(flatten)]
    pub run: RunHeader,
    /// What the source adds.
    #[serde(flatten)]
    pub source: Source,
    /// The metrics: `position`, `attitude`, `force_variance`, `torque_variance`.
    #[serde(flatten)]
    pub metrics: MetricsView,
}

/// The metrics as the JSON shows them. Free flight has no desired pose to
/// track, so its `position` and `attitude` figures are null there (the
/// wrench variances stay); the figures themselves are kept, as distances
/// from home, for the table and the plots.
#[derive(Clone, Debug)]
pub struct MetricsView {
    /// The figures.
    pub metrics: Metrics,
    /// False in free flight.
    pub tracked: bool,
}

impl std::ops::Deref for MetricsView {
    type Target = Metrics;
    fn deref(&self) -> &Metrics {
        &self.metrics
    }
}

impl Serialize for MetricsView {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap as _;
        if self.tracked {
            return self.metrics.serialize(s);
        }
        let mut m = s.serialize_map(Some(4))?;
        m.serialize_entry("position", &None::<()>)?;
        m.serialize_entry("attitude", &None::<()>)?;
        m.serialize_entry("force_variance", &self.metrics.force_variance)?;
        m.serialize_entry("torque_variance", &self.metrics.torque_variance)?;
        m.end()
    }
}

impl RunReport {
    /// The report of `result`, run from `scenario` in `wall_time_s`.
    #[must_use]
    pub fn of_run(scenario: &Scenario, result: &RunResult, wall_time_s: f64) -> Self {
        let (outcome, cycle, reason) = match result.outcome {
            Outcome::Completed => ("completed", None, None),
            Outcome::Diverged { cycle, why } => ("diverged", Some(cycle), Some(why.reason())),
            Outcome::Stopped { .. } => ("stopped", None, None),
        };
        let simulated = result.cycles_run as f64 / scenario.rate_hz;
        Self {
            run: RunHeader {
                controller: scenario.law.as_str().to_string(),
                noise: scenario.noise_preset.as_str().to_string(),
                seed: scenario.seed,
                formulation: scenario.formulation.as_str().to_string(),
                scenario: scenario.kind.as_str().to_string(),
                cycles: result.cycles_run,
                planned_cycles: scenario.cycles,
                rate_hz: scenario.rate_hz,
                duration_s: scenario.duration_s(),
            },
            source: Source::Ran(Ran {
                outcome,
                diverged_at_cycle: cycle,
                divergence_reason: reason,
                rotors: result.rotors,
                wall_time_s,
                realtime_factor: if wall_time_s > 0.0 {
                    simulated / wall_time_s
                } else {
                    0.0
                },
                log: None,
                peak_rss_kib: None,
                faults: FaultJson::of(&scenario.faults, result.cycles_run),
            }),
            metrics: MetricsView {
                metrics: result.metrics,
                tracked: scenario.kind != crate::config::ScenarioKind::Free,
            },
        }
    }

    /// The report of the run that wrote `log` (read from `path`): the
    /// metrics to the last bit, and for logs of `run` its timing and misses.
    #[must_use]
    pub fn of_log(log: &logs::RunLog, path: &Path) -> Self {
        let cycles = log.cycles.len() as u64;
        let i = &log.info;
        let completed = log.complete && cycles == i.planned_cycles;
        let timed = i.has_timing();
        Self {
            run: RunHeader {
                controller: i.controller.clone(),
                noise: i.noise.clone(),
                seed: i.seed,
                formulation: i.formulation.clone(),
                scenario: i.scenario.clone(),
                cycles,
                planned_cycles: i.planned_cycles,
                rate_hz: i.rate_hz,
                duration_s: i.planned_cycles as f64 / i.rate_hz,
            },
            source: Source::ReadBack(Box::new(ReadBack {
                mode: i.mode.clone(),
                complete_file: log.complete,
                timing: timed.then(|| log.timings().summary()),
                misses: timed.then(|| log.misses()),
                events: log.events.clone(),
                log: path.display().to_string(),
            })),
            metrics: MetricsView {
                metrics: log.metrics(completed),
                tracked: i.scenario != "free",
            },
        }
    }

    /// Names the log the run wrote and this process's peak memory (a run
    /// that just ran; nothing for one read back).
    #[must_use]
    pub fn with_log_and_memory(mut self, log: Option<&Path>, peak_rss_kib: Option<u64>) -> Self {
        if let Source::Ran(r) = &mut self.source {
            r.log = log.map(|p| p.display().to_string());
            r.peak_rss_kib = peak_rss_kib;
        }
        self
    }

    /// How a run that ran here ended; `None` for one read back.
    #[must_use]
    pub fn outcome(&self) -> Option<&'static str> {
        match &self.source {
            Source::Ran(r) => Some(r.outcome),
            Source::ReadBack(_) => None,
        }
    }

    /// One line of JSON.
    pub fn to_json(&self) -> serde_json::Result<String> {
        serde_json::to_string(self)
    }

    /// The readable table.
    #[must_use]
    pub fn to_table(&self) -> String {
        match &self.source {
            Source::Ran(r) => self.ran_table(r),
            Source::ReadBack(b) => self.read_back_table(b),
        }
    }

    fn ran_table(&self, ran: &Ran) -> String {
        let (h, m) = (&self.run, &self.metrics);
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
            h.controller,
            h.noise,
            h.seed,
            h.formulation,
            h.cycles,
            h.rate_hz,
            h.duration_s,
            ran.outcome
        );
        if let (Some(c), Some(r)) = (ran.diverged_at_cycle, &ran.divergence_reason) {
            let _ = writeln!(o, "diverged at cycle {c}: {r}");
        }
        let mut figures = Table::new([
            Column::left("").width(26),
            Column::right("position").width(18),
            Column::right("attitude (MRP)").width(18),
        ]);
        for (name, position, attitude) in [
            (
                "overshoot",
                format!("{:.4} m", m.position.overshoot_m),
                format!("{:.4}", m.attitude.overshoot),
            ),
            (
                "settling time (2 %)",
                opt(m.position.settling_time_s, "s"),
                opt(m.attitude.settling_time_s, "s"),
            ),
            (
                "settling time (5 %)",
                opt(m.position.settling_time_5pct_s, "s"),
                opt(m.attitude.settling_time_5pct_s, "s"),
            ),
            (
                "steady-state error",
                opt_e(m.position.steady_state_error_m, "m"),
                opt_e(m.attitude.steady_state_error, ""),
            ),
            (
                "variance sum (AFV/ATV)",
                format!("{:.4} N²", m.position.force_variance_sum),
                format!("{:.4e} N²m²", m.attitude.torque_variance_sum),
            ),
        ] {
            figures.row([name.to_string(), position, attitude]);
        }
        o.push_str(&figures.text());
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
            ran.rotors.infeasible_cycles, ran.rotors.max_rotor_speed_radps
        );
        let _ = writeln!(
            o,
            "wall time {:.4} s ({:.0}x real time)",
            ran.wall_time_s, ran.realtime_factor
        );
        o
    }

    fn read_back_table(&self, b: &ReadBack) -> String {
        let (h, m) = (&self.run, &self.metrics);
        let mut o = String::new();
        let _ = writeln!(
            o,
            "{}: {} | {} | noise {} (seed {}) | {} of {} cycles at {} Hz{}",
            b.log,
            h.controller,
            b.mode,
            h.noise,
            h.seed,
            h.cycles,
            h.planned_cycles,
            h.rate_hz,
            if b.complete_file {
                ""
            } else {
                " | file cut short"
            }
        );
        let f = |x: Option<f64>| x.map_or("N/A".to_string(), |v| format!("{v:.4}"));
        let _ = writeln!(
            o,
            "position: OS {:.4} m, ST {} s, SSE {} m, AFV {:.4} N²",
            m.position.overshoot_m,
            f(m.position.settling_time_s),
            f(m.position.steady_state_error_m),
            m.position.force_variance_sum
        );
        let _ = writeln!(
            o,
            "attitude: OS {:.4}, ST {} s, SSE {}, ATV {:.4e} N²m²",
            m.attitude.overshoot,
            f(m.attitude.settling_time_s),
            f(m.attitude.steady_state_error),
            m.attitude.torque_variance_sum
        );
        if let (Some(t), Some(x)) = (&b.timing, &b.misses) {
            let us = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
            for (name, l) in [
                ("wakeup", &t.wakeup),
                ("round_trip", &t.round_trip),
                ("cycle", &t.cycle),
            ] {
                let _ = writeln!(
                    o,
                    "{name} [us]: p50 {} p99 {} max {} ({} values)",
                    us(l.p50_us),
                    us(l.p99_us),
                    us(l.max_us),
                    l.count
                );
            }
            let _ = writeln!(
                o,
                "misses: host_late {} controller_late {} non_finite {} out_of_limit {} fallback_applied {}",
                x.host_late, x.controller_late, x.non_finite, x.out_of_limit, x.fallback_applied
            );
        }
        for e in &b.events {
            let _ = writeln!(o, "event at cycle {}: {} ({})", e.cycle, e.kind, e.detail);
        }
        o
    }
}

/// The CSV columns of `--trace`, in order.
pub const TRACE_HEADER: &str = "t,rx,ry,rz,px,py,pz,fx,fy,fz,tx,ty,tz";

/// The columns a free-flight trace adds: the vehicle's true position in the
/// inertial frame (x east, y north, z up) and the motor commands applied.
pub const FREE_FLIGHT_COLUMNS: &str = "x,y,z,u1,u2,u3,u4,u5,u6,u7,u8";

/// Writes the per-cycle CSV trace; remembers the first I/O error so the loop
/// never has to handle one.
pub struct TraceWriter {
    out: BufWriter<File>,
    line: String,
    error: Option<std::io::Error>,
    free_flight: bool,
}

impl TraceWriter {
    /// Creates the file and writes the header: [`TRACE_HEADER`], and for
    /// `free_flight` [`FREE_FLIGHT_COLUMNS`] after it.
    pub fn create(path: &Path, free_flight: bool) -> std::io::Result<Self> {
        let mut out = BufWriter::with_capacity(1 << 20, File::create(path)?);
        if free_flight {
            writeln!(out, "{TRACE_HEADER},{FREE_FLIGHT_COLUMNS}")?;
        } else {
            writeln!(out, "{TRACE_HEADER}")?;
        }
        Ok(Self {
            out,
            line: String::with_capacity(512),
            error: None,
            free_flight,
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
        if self.free_flight {
            let p = c.vehicle.position;
            let u = c.motors.unwrap_or([0.0; 8]);
            for v in [p.x, p.y, p.z].iter().chain(u.iter()) {
                let _ = write!(self.line, ",{v:.16e}");
            }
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
