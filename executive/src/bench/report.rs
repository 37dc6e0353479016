//! What `octohil bench` prints: the JSON object, the human-readable table,
//! the markdown section for BENCHMARKS.md, and the splice of that section
//! into a file between its markers.
//!
//! The figures and the ratios are each one [`Table`], built once and drawn
//! as text or as markdown; only the prose around them differs between the
//! two. The file I/O here is the splice's alone.

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

use serde::Serialize;

use super::executive::{AfapFigures, ExecutiveFigures};
use super::logger::LoggerFigures;
use super::stats::{ratio, Figures};
use crate::table::{Column, Table};

/// The line that opens the bench's section in a markdown file.
pub const BEGIN_MARKER: &str = "<!-- octohil bench: begin -->";
/// The line that closes it.
pub const END_MARKER: &str = "<!-- octohil bench: end -->";

/// The host the figures were measured on.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Machine {
    /// `lscpu`'s model name.
    pub model: Option<String>,
    /// CPUs available (`nproc`).
    pub nproc: usize,
    /// `lscpu`'s hypervisor vendor, on a virtual machine.
    pub hypervisor: Option<String>,
    /// `uname -r`.
    pub kernel: Option<String>,
    /// When the bench ran (UTC, ISO 8601).
    pub date: String,
    /// The CPU every real-time measurement ran on.
    pub cpu: usize,
    /// Their SCHED_FIFO priority.
    pub priority: u8,
}

impl Machine {
    /// This host, now.
    #[must_use]
    pub fn this_host(cpu: usize, priority: u8) -> Self {
        let lscpu = command_output("lscpu", &[]).unwrap_or_default();
        let field = |name: &str| {
            lscpu.lines().find_map(|l| {
                let (k, v) = l.split_once(':')?;
                (k.trim() == name).then(|| v.trim().to_string())
            })
        };
        Self {
            model: field("Model name"),
            nproc: std::thread::available_parallelism().map_or(1, std::num::NonZero::get),
            hypervisor: field("Hypervisor vendor"),
            kernel: command_output("uname", &["-r"]).map(|s| s.trim().to_string()),
            date: utc_now(),
            cpu,
            priority,
        }
    }
}

fn command_output(cmd: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(cmd).args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Now, as `YYYY-MM-DDTHH:MM:SSZ`.
fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    utc(secs)
}

/// A Unix time as `YYYY-MM-DDTHH:MM:SSZ` (the civil-from-days algorithm
/// of H. Hinnant, proleptic Gregorian).
fn utc(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

pub use super::rounds::WakeupRatios;

/// The headline figures: ratios at 1 kHz, and two absolute figures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Ratios {
    /// Executive over cyclictest at 1 kHz.
    #[serde(flatten)]
    pub wakeup: WakeupRatios,
    /// Round trip p50, executive / raw iceoryx2 (deadline-bounded waits).
    pub round_trip: Option<f64>,
    /// Round trip p99, executive / raw iceoryx2 (deadline-bounded waits).
    pub round_trip_p99: Option<f64>,
    /// `run --afap`: simulated seconds per wall second (the median run).
    pub afap_realtime_factor: Option<f64>,
    /// Records the logger dropped at 10 kHz.
    pub logger_drops: Option<u64>,
}

/// Everything `octohil bench` measured.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct BenchReport {
    /// The host.
    pub machine: Machine,
    /// The command that measured it.
    pub command: String,
    /// Duration of each real-time measurement at 1 kHz [s] (10 kHz: half).
    pub seconds: f64,
    /// The headline ratios (1 kHz).
    pub ratios: Ratios,
    /// Executive over cyclictest at 10 kHz.
    pub ratios_10000hz: WakeupRatios,
    /// cyclictest at 1 kHz.
    pub cyclictest_1000hz: Option<Figures>,
    /// The executive in real time at 1 kHz: wake-ups.
    pub executive_1000hz: Option<ExecutiveFigures>,
    /// cyclictest at 10 kHz.
    pub cyclictest_10000hz: Option<Figures>,
    /// The executive in real time at 10 kHz: wake-ups.
    pub executive_10000hz: Option<ExecutiveFigures>,
    /// Raw iceoryx2 round trip at 1 kHz, waits bounded by 0.8 T (the
    /// executive's mode).
    pub raw_round_trip: Option<Figures>,
    /// Raw iceoryx2 round trip at 1 kHz, one long wait.
    pub raw_round_trip_long_wait: Option<Figures>,
    /// The executive's state -> controller -> wrench round trip (1 kHz run).
    pub executive_round_trip: Option<Figures>,
    /// `run --afap`.
    pub afap: Option<AfapFigures>,
    /// The paper's scenario flown in process, as a campaign flies it.
    pub campaign: Option<super::campaign::CampaignFigures>,
    /// The logger at 10 kHz (zstd chunks, as `run` writes).
    pub logger: Option<LoggerFigures>,
    /// Why a measurement has no figures, one line each.
    pub errors: Vec<String>,
    /// The spinning executive (`--spin-us`) over cyclictest at 1 kHz: the
    /// median over the rounds.
    pub ratios_spin: WakeupRatios,
    /// The spin window of that executive [µs].
    pub spin_us: u64,
    /// The executive at 1 kHz with the spinning release (the median round).
    pub executive_spin_1000hz: Option<ExecutiveFigures>,
    /// Each round's ratios, in order (`ratios`, `ratios_spin` and
    /// `ratios_10000hz` are their medians).
    pub rounds: Vec<super::rounds::RoundRatios>,
    /// The min-max of each ratio over the rounds.
    pub spread: Spreads,
    /// The executive at 1 kHz with the spinning release and polled hops
    /// (`--spin-us` [`Self::spin_us`], `--poll-us` [`Self::poll_us`]; the
    /// median round), its `timing` as `run --json` has it.
    pub executive_polled: Option<ExecutiveFigures>,
    /// The polled hops' window of that executive [µs].
    pub poll_us: u64,
    /// Raw iceoryx2 round trip at 1 kHz with polled hops on two CPUs.
    pub raw_round_trip_polled: Option<Figures>,
    /// The polled executive's round trip over the raw polled one.
    pub ratios_polled: PolledRatios,
}

/// The polled executive against the raw polled round trip.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PolledRatios {
    /// Round trip p50, polled executive / raw polled iceoryx2.
    pub round_trip: Option<f64>,
    /// Round trip p99, polled executive / raw polled iceoryx2.
    pub round_trip_p99: Option<f64>,
}

/// The min-max over the rounds of `ratios`, `ratios_spin` and
/// `ratios_10000hz`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spreads {
    /// Of `ratios`' wake-up keys.
    pub ratios: super::rounds::Spread,
    /// Of `ratios_spin`.
    pub ratios_spin: super::rounds::Spread,
    /// Of `ratios_10000hz`.
    pub ratios_10000hz: super::rounds::Spread,
}

/// The p50 and p99 round-trip ratio rows labelled `labels`: each ratio
/// and the two figures it divides.
fn round_trip_rows(
    labels: [&'static str; 2],
    (p50, p99): (Option<f64>, Option<f64>),
    executive: Option<Figures>,
    raw: Option<Figures>,
) -> Vec<(&'static str, String, String)> {
    let f = |v: Option<f64>| v.map_or("null".to_string(), |v| format!("{v:.2}"));
    let us = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1} us"));
    let pick: [fn(&Figures) -> Option<f64>; 2] = [|x| x.p50_us, |x| x.p99_us];
    labels
        .into_iter()
        .zip([p50, p99])
        .zip(pick)
        .map(|((label, value), g)| {
            let figures = format!(
                "{} / {}",
                us(executive.as_ref().and_then(g)),
                us(raw.as_ref().and_then(g))
            );
            (label, f(value), figures)
        })
        .collect()
}

/// One row of figures as printed: p50, p90, p99, max [us] to 0.1, the late
/// share to 1e-4 (`-` where none), and the count.
fn cells(x: &Figures) -> [String; 6] {
    let us = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
    [
        us(x.p50_us),
        us(x.p90_us),
        us(x.p99_us),
        us(x.max_us),
        x.late_share.map_or("-".to_string(), |v| format!("{v:.4}")),
        x.count.to_string(),
    ]
}

impl BenchReport {
    /// Fills in the ratios: the medians over `rounds` when there are any
    /// (with their spreads), else from the single set of raw figures.
    pub fn compute_ratios(&mut self) {
        let (polled, raw) = (
            self.executive_polled.map(|e| e.round_trip),
            self.raw_round_trip_polled,
        );
        self.ratios_polled = PolledRatios {
            round_trip: ratio(polled.and_then(|f| f.p50_us), raw.and_then(|f| f.p50_us)),
            round_trip_p99: ratio(polled.and_then(|f| f.p99_us), raw.and_then(|f| f.p99_us)),
        };
        if self.rounds.is_empty() {
            self.compute_single_ratios();
            return;
        }
        use super::rounds::{round_trip_ratios, summarise};
        let each = |f: fn(&super::rounds::RoundRatios) -> WakeupRatios| {
            summarise(&self.rounds.iter().map(f).collect::<Vec<_>>())
        };
        let (wakeup, ratios) = each(|r| r.ratios);
        let (spin, ratios_spin) = each(|r| r.ratios_spin);
        let (ten, ratios_10000hz) = each(|r| r.ratios_10000hz);
        let (round_trip, round_trip_p99) =
            round_trip_ratios(&self.rounds, self.raw_round_trip.as_ref());
        self.ratios = Ratios {
            wakeup,
            round_trip,
            round_trip_p99,
            afap_realtime_factor: self.afap.as_ref().map(|a| a.realtime_factor),
            logger_drops: self.logger.as_ref().map(|l| l.drops),
        };
        self.ratios_spin = spin;
        self.ratios_10000hz = ten;
        self.spread = Spreads {
            ratios,
            ratios_spin,
            ratios_10000hz,
        };
    }

    /// The ratios of one set of raw figures.
    fn compute_single_ratios(&mut self) {
        let (raw, exec_rt) = (self.raw_round_trip, self.executive_round_trip);
        self.ratios = Ratios {
            wakeup: WakeupRatios::new(
                self.executive_1000hz.as_ref(),
                self.cyclictest_1000hz.as_ref(),
            ),
            round_trip: ratio(exec_rt.and_then(|f| f.p50_us), raw.and_then(|f| f.p50_us)),
            round_trip_p99: ratio(exec_rt.and_then(|f| f.p99_us), raw.and_then(|f| f.p99_us)),
            afap_realtime_factor: self.afap.as_ref().map(|a| a.realtime_factor),
            logger_drops: self.logger.as_ref().map(|l| l.drops),
        };
        self.ratios_10000hz = WakeupRatios::new(
            self.executive_10000hz.as_ref(),
            self.cyclictest_10000hz.as_ref(),
        );
        self.ratios_spin = WakeupRatios::new(
            self.executive_spin_1000hz.as_ref(),
            self.cyclictest_1000hz.as_ref(),
        );
    }

    /// The rows of the figures table: name and figures.
    fn rows(&self) -> Vec<(String, Option<Figures>)> {
        // The real-time figures are one round's: its share of the seconds.
        let s = self.seconds / self.rounds.len().max(1) as f64;
        let half = s / 2.0;
        vec![
            (format!("cyclictest 1 kHz ({s} s)"), self.cyclictest_1000hz),
            (
                format!("executive wake-up 1 kHz ({s} s)"),
                self.executive_1000hz.map(|e| e.wakeup),
            ),
            (
                format!(
                    "executive wake-up 1 kHz, --spin-us {} ({s} s)",
                    self.spin_us
                ),
                self.executive_spin_1000hz.map(|e| e.wakeup),
            ),
            (
                format!("cyclictest 10 kHz ({half} s)"),
                self.cyclictest_10000hz,
            ),
            (
                format!("executive wake-up 10 kHz ({half} s)"),
                self.executive_10000hz.map(|e| e.wakeup),
            ),
            (
                "raw iceoryx2 round trip, waits bounded by 0.8 T (1 kHz)".to_string(),
                self.raw_round_trip,
            ),
            (
                "raw iceoryx2 round trip, one long wait (1 kHz)".to_string(),
                self.raw_round_trip_long_wait,
            ),
            (
                "executive round trip state -> controller -> wrench (1 kHz)".to_string(),
                self.executive_round_trip,
            ),
            (
                "raw iceoryx2 round trip, polled hops on two CPUs (1 kHz)".to_string(),
                self.raw_round_trip_polled,
            ),
            (
                format!(
                    "polled executive round trip (--spin-us {} --poll-us {})",
                    self.spin_us, self.poll_us
                ),
                self.executive_polled.map(|e| e.round_trip),
            ),
            (
                "polled executive cycle, release -> applied wrench".to_string(),
                self.executive_polled.map(|e| e.timing.cycle),
            ),
            (
                "executive cycle, release -> applied wrench (1 kHz)".to_string(),
                self.executive_1000hz.map(|e| e.timing.cycle),
            ),
        ]
    }

    /// Four wake-up ratio rows (p50, p90, p99, late share) labelled
    /// `labels`: the median (and with several rounds its min-max), and the
    /// two figures of the median round it divides.
    fn wakeup_rows(
        &self,
        labels: [&'static str; 4],
        r: &WakeupRatios,
        spread: &super::rounds::Spread,
        e: Option<&ExecutiveFigures>,
        c: Option<&Figures>,
    ) -> Vec<(&'static str, String, String)> {
        let several = self.rounds.len() > 1;
        let value = |v: Option<f64>, lo: Option<f64>, hi: Option<f64>| match (v, lo, hi) {
            (Some(v), Some(lo), Some(hi)) if several => format!("{v:.2} ({lo:.2}-{hi:.2})"),
            (Some(v), _, _) => format!("{v:.2}"),
            _ => "null".to_string(),
        };
        let us = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1} us"));
        let share = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4}"));
        let pair = |g: fn(&Figures) -> Option<f64>, fmt: &dyn Fn(Option<f64>) -> String| {
            format!(
                "{} / {}",
                fmt(e.and_then(|e| g(&e.wakeup))),
                fmt(c.and_then(g))
            )
        };
        let (lo, hi) = (&spread.min, &spread.max);
        vec![
            (
                labels[0],
                value(r.wakeup_p50, lo.wakeup_p50, hi.wakeup_p50),
                pair(|f| f.p50_us, &us),
            ),
            (
                labels[1],
                value(r.wakeup_p90, lo.wakeup_p90, hi.wakeup_p90),
                pair(|f| f.p90_us, &us),
            ),
            (
                labels[2],
                value(r.wakeup_p99, lo.wakeup_p99, hi.wakeup_p99),
                pair(|f| f.p99_us, &us),
            ),
            (
                labels[3],
                value(r.late_share, lo.late_share, hi.late_share),
                pair(|f| f.late_share, &share),
            ),
        ]
    }

    /// The ratio rows: name, value, and the two figures it divides.
    fn ratio_rows(&self) -> Vec<(&'static str, String, String)> {
        let c1 = self.cyclictest_1000hz.as_ref();
        let mut rows = self.wakeup_rows(
            [
                "wakeup_p50 (1 kHz, executive / cyclictest)",
                "wakeup_p90 (1 kHz)",
                "wakeup_p99 (1 kHz)",
                "late_share (1 kHz, > T/2)",
            ],
            &self.ratios.wakeup,
            &self.spread.ratios,
            self.executive_1000hz.as_ref(),
            c1,
        );
        rows.extend(self.wakeup_rows(
            [
                "spin wakeup_p50 (1 kHz, --spin-us)",
                "spin wakeup_p90 (1 kHz)",
                "spin wakeup_p99 (1 kHz)",
                "spin late_share (1 kHz)",
            ],
            &self.ratios_spin,
            &self.spread.ratios_spin,
            self.executive_spin_1000hz.as_ref(),
            c1,
        ));
        rows.extend(self.wakeup_rows(
            [
                "wakeup_p50 (10 kHz)",
                "wakeup_p90 (10 kHz)",
                "wakeup_p99 (10 kHz)",
                "late_share (10 kHz, > T/2)",
            ],
            &self.ratios_10000hz,
            &self.spread.ratios_10000hz,
            self.executive_10000hz.as_ref(),
            self.cyclictest_10000hz.as_ref(),
        ));
        rows.extend(round_trip_rows(
            [
                "round_trip p50 (executive / raw iceoryx2)",
                "round_trip p99 (executive / raw iceoryx2)",
            ],
            (self.ratios.round_trip, self.ratios.round_trip_p99),
            self.executive_round_trip,
            self.raw_round_trip,
        ));
        rows.extend(round_trip_rows(
            [
                "polled round_trip p50 (executive / raw polled)",
                "polled round_trip p99 (executive / raw polled)",
            ],
            (
                self.ratios_polled.round_trip,
                self.ratios_polled.round_trip_p99,
            ),
            self.executive_polled.map(|e| e.round_trip),
            self.raw_round_trip_polled,
        ));
        rows
    }

    fn notes(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !self.rounds.is_empty() {
            out.push(format!(
                "{} interleaved rounds (odd ones in reverse order); each ratio is the median over them, (min-max) beside it; the figures above are the median round's, each measurement's seconds split over the rounds",
                self.rounds.len()
            ));
        }
        match &self.afap {
            Some(a) => out.push(format!(
                "run --afap ({} s scenario): {:.0}x real time, {} (all: {})",
                a.simulated_s,
                a.realtime_factor,
                match a.runs.len() {
                    1 => "one run".to_string(),
                    n => format!("median of {n} runs"),
                },
                a.runs
                    .iter()
                    .map(|f| format!("{f:.0}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
            None => out.push("run --afap: no figures".to_string()),
        }
        match &self.campaign {
            Some(c) => out.push(format!(
                "campaign (the paper's 20-s scenario in process, as `campaign run` flies it): {:.2} ms a run on one thread (median of {}, fastest {:.2}); {:.1} runs/s per core with {} threads at once",
                c.ms_per_run, c.runs, c.ms_per_run_min, c.runs_per_s_per_core, c.threads
            )),
            None => out.push("campaign: no figures".to_string()),
        }
        match &self.logger {
            Some(l) => {
                let ns =
                    |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{:.0}", v * 1000.0));
                out.push(format!(
                    "logger at {} kHz ({} chunks, {} records): {} dropped; push p50 {} ns, p99 {} ns, p99.9 {} ns, max {} ns; {:.0} bytes/cycle",
                    l.rate_hz / 1000,
                    l.compression,
                    l.cycles,
                    l.drops,
                    ns(l.push.p50_us),
                    ns(l.push.p99_us),
                    ns(l.push.p999_us),
                    ns(l.push.max_us),
                    l.bytes_per_cycle
                ));
            }
            None => out.push("logger: no figures".to_string()),
        }
        let cpu = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2} s"));
        for (mode, e) in [
            ("plain", &self.executive_1000hz),
            ("--spin-us", &self.executive_spin_1000hz),
            ("--spin-us --poll-us", &self.executive_polled),
        ] {
            if let Some(e) = e {
                let c = &e.cpu_time_s;
                out.push(format!(
                    "CPU time at 1 kHz, {mode} ({} cycles): executive {}, plant {}, controller {}",
                    e.cycles,
                    cpu(c.executive),
                    cpu(c.plant),
                    cpu(c.controller)
                ));
            }
        }
        for (rate, e) in [
            ("1 kHz", &self.executive_1000hz),
            ("10 kHz", &self.executive_10000hz),
            ("1 kHz polled", &self.executive_polled),
        ] {
            if let Some(e) = e {
                out.push(format!(
                    "executive {rate}: {} cycles, {} ran late to catch up (not in the wake-ups), {} controller misses, {} log records dropped",
                    e.cycles, e.catch_up, e.controller_late, e.logger_dropped
                ));
            }
        }
        out
    }

    /// The figures of every measurement, a row each.
    fn figures_table(&self) -> Table<7> {
        let figure = |header: &str, markdown: &str, width: usize| {
            Column::right(header)
                .markdown_header(markdown)
                .gap(1)
                .width(width)
        };
        let mut t = Table::new([
            Column::left("measurement [us]")
                .markdown_header("measurement")
                .width(62),
            figure("p50", "p50 (us)", 8),
            figure("p90", "p90 (us)", 8),
            figure("p99", "p99 (us)", 8),
            figure("max", "max (us)", 9),
            figure("late>T/2", "late share (> T/2)", 10),
            figure("count", "samples", 8),
        ]);
        for (name, fig) in self.rows() {
            match fig {
                Some(x) => {
                    let [p50, p90, p99, max, late, count] = cells(&x);
                    t.row([name, p50, p90, p99, max, late, count]);
                }
                None => t.absent(name, "(no figures)", "not measured"),
            }
        }
        t
    }

    /// The ratios, a row each, with the two figures each divides.
    fn ratios_table(&self) -> Table<3> {
        let mut t = Table::new([
            Column::left("ratio").width(46),
            Column::right("value").gap(1).width(7),
            Column::left("executive / reference").gap(3),
        ]);
        for (name, value, figures) in self.ratio_rows() {
            t.row([name.to_string(), value, figures]);
        }
        t
    }

    /// The human-readable table (the default output).
    #[must_use]
    pub fn to_table(&self) -> String {
        let mut o = String::new();
        let m = &self.machine;
        let _ = writeln!(
            o,
            "host: {} | {} CPUs{} | kernel {} | {}",
            m.model.as_deref().unwrap_or("unknown CPU"),
            m.nproc,
            m.hypervisor
                .as_ref()
                .map_or(String::new(), |h| format!(" | hypervisor {h}")),
            m.kernel.as_deref().unwrap_or("?"),
            m.date
        );
        let _ = writeln!(
            o,
            "every real-time measurement: SCHED_FIFO {} on CPU {}, one at a time",
            m.priority, m.cpu
        );
        let _ = writeln!(o);
        o.push_str(&self.figures_table().text());
        let _ = writeln!(o);
        o.push_str(&self.ratios_table().text());
        let _ = writeln!(o);
        for n in self.notes() {
            let _ = writeln!(o, "{n}");
        }
        for e in &self.errors {
            let _ = writeln!(o, "not measured: {e}");
        }
        o
    }

    /// The markdown section for BENCHMARKS.md, markers included.
    #[must_use]
    pub fn to_markdown(&self) -> String {
        let mut o = String::new();
        let m = &self.machine;
        let _ = writeln!(o, "{BEGIN_MARKER}");
        let _ = writeln!(
            o,
            "## `octohil bench`: the executive against the host's own limits"
        );
        let _ = writeln!(o);
        let _ = writeln!(o, "### Machine");
        let _ = writeln!(o);
        let _ = writeln!(
            o,
            "- CPU (`lscpu`): `{}`",
            m.model.as_deref().unwrap_or("unknown")
        );
        let _ = writeln!(o, "- `nproc`: {}", m.nproc);
        let _ = writeln!(
            o,
            "- Hypervisor vendor: {}",
            m.hypervisor
                .as_deref()
                .map_or("none (bare metal)".to_string(), |h| format!("`{h}`"))
        );
        let _ = writeln!(
            o,
            "- Kernel (`uname -r`): `{}`",
            m.kernel.as_deref().unwrap_or("?")
        );
        let _ = writeln!(o, "- Date: {}", m.date);
        let _ = writeln!(
            o,
            "- Every real-time measurement: SCHED_FIFO {} on CPU {}, one at a time.",
            m.priority, m.cpu
        );
        let _ = writeln!(o);
        let _ = writeln!(o, "### Command");
        let _ = writeln!(o);
        let _ = writeln!(o, "```sh");
        let _ = writeln!(o, "{}", self.command);
        let _ = writeln!(o, "```");
        let _ = writeln!(o);
        let _ = writeln!(o, "### Figures");
        let _ = writeln!(o);
        o.push_str(&self.figures_table().markdown());
        let _ = writeln!(o);
        let _ = writeln!(o, "### Ratios");
        let _ = writeln!(o);
        o.push_str(&self.ratios_table().markdown());
        let _ = writeln!(o);
        for n in self.notes() {
            let _ = writeln!(o, "- {n}");
        }
        for e in &self.errors {
            let _ = writeln!(o, "- not measured: {e}");
        }
        let _ = writeln!(o, "{END_MARKER}");
        o
    }
}

/// A file whose markers cannot be spliced into.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum SpliceError {
    /// One marker without the other.
    #[error("found `{found}` but not `{missing}`; fix the markers by hand (nothing was written)")]
    Unpaired {
        /// The marker present.
        found: &'static str,
        /// The marker missing.
        missing: &'static str,
    },
    /// The end marker before the begin marker.
    #[error("`{END_MARKER}` comes before `{BEGIN_MARKER}`; fix the markers by hand (nothing was written)")]
    OutOfOrder,
    /// More than one section.
    #[error("`{0}` appears more than once; keep one section (nothing was written)")]
    Repeated(&'static str),
}

/// `existing` with the text from the begin marker to the end marker
/// (both included) replaced by `section` (which carries its own markers),
/// or `section` appended at the end where there are no markers. Everything
/// else is kept byte for byte. One marker alone, markers out of order or
/// repeated are an error, and nothing is changed.
pub fn splice(existing: &str, section: &str) -> Result<String, SpliceError> {
    let begins: Vec<usize> = existing
        .match_indices(BEGIN_MARKER)
        .map(|(i, _)| i)
        .collect();
    let ends: Vec<usize> = existing.match_indices(END_MARKER).map(|(i, _)| i).collect();
    let section = section.trim_end_matches('\n');
    match (begins.as_slice(), ends.as_slice()) {
        ([], []) => {
            let mut out = existing.to_string();
            if !out.is_empty() {
                if !out.ends_with('\n') {
                    out.push('\n');
                }
                out.push('\n');
            }
            out.push_str(section);
            out.push('\n');
            Ok(out)
        }
        ([b], [e]) if b < e => {
            let end = e + END_MARKER.len();
            Ok(format!("{}{section}{}", &existing[..*b], &existing[end..]))
        }
        ([_], [_]) => Err(SpliceError::OutOfOrder),
        ([_], []) => Err(SpliceError::Unpaired {
            found: BEGIN_MARKER,
            missing: END_MARKER,
        }),
        ([], [_]) => Err(SpliceError::Unpaired {
            found: END_MARKER,
            missing: BEGIN_MARKER,
        }),
        (b, _) if b.len() > 1 => Err(SpliceError::Repeated(BEGIN_MARKER)),
        _ => Err(SpliceError::Repeated(END_MARKER)),
    }
}

/// A file that could not be updated.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// Reading or writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// Its markers are broken.
    #[error("{path}: {source}")]
    Markers {
        /// The file.
        path: String,
        /// Which.
        source: SpliceError,
    },
}

/// The text of the file at `path` (empty if missing), checked to take a
/// section: run before measuring, so a broken file fails at once.
pub fn check_file(path: &Path) -> Result<String, WriteError> {
    let name = path.display().to_string();
    let existing = match std::fs::read_to_string(path) {
        Ok(s) => s,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(source) => return Err(WriteError::Io { path: name, source }),
    };
    splice(&existing, "").map_err(|source| WriteError::Markers { path: name, source })?;
    Ok(existing)
}

/// Splices `section` into the file at `path` (created if missing): the new
/// text goes to a temporary file beside it, renamed over it, so a failure
/// never leaves the file half-written.
pub fn write_section(path: &Path, section: &str) -> Result<(), WriteError> {
    let name = path.display().to_string();
    let io = |source| WriteError::Io {
        path: name.clone(),
        source,
    };
    let existing = check_file(path)?;
    let text = splice(&existing, section).map_err(|source| WriteError::Markers {
        path: name.clone(),
        source,
    })?;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".octohil-bench-{}.tmp", std::process::id()));
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section(body: &str) -> String {
        format!("{BEGIN_MARKER}\n{body}\n{END_MARKER}\n")
    }

    #[test]
    fn replaces_the_text_between_the_markers_and_keeps_the_rest() {
        let old = format!(
            "# Benchmarks\n\nintro\n\n{}\n## Later issue\n\ntext\n",
            section("old figures")
        );
        let new = splice(&old, &section("new figures")).expect("splices");
        assert_eq!(
            new,
            format!(
                "# Benchmarks\n\nintro\n\n{}\n## Later issue\n\ntext\n",
                section("new figures")
            )
        );
        // Splicing again changes nothing more.
        assert_eq!(splice(&new, &section("new figures")).expect("again"), new);
        // Markers in the middle of a line: the text around them is kept.
        let inline = format!("a {BEGIN_MARKER} x {END_MARKER} b");
        assert_eq!(splice(&inline, "S").expect("inline"), "a S b");
    }

    #[test]
    fn appends_the_section_where_there_are_no_markers() {
        assert_eq!(
            splice("# Benchmarks\n\ntext\n", &section("f")).expect("appends"),
            format!("# Benchmarks\n\ntext\n\n{}", section("f"))
        );
        assert_eq!(
            splice("no newline", &section("f")).expect("appends"),
            format!("no newline\n\n{}", section("f"))
        );
        assert_eq!(splice("", &section("f")).expect("empty"), section("f"));
    }

    #[test]
    fn broken_markers_are_an_error_and_nothing_is_lost() {
        let only_begin = format!("keep\n{BEGIN_MARKER}\nfigures\n");
        let e = splice(&only_begin, &section("f")).expect_err("only begin");
        assert_eq!(
            e,
            SpliceError::Unpaired {
                found: BEGIN_MARKER,
                missing: END_MARKER
            }
        );
        assert!(
            e.to_string().contains("not `<!-- octohil bench: end -->`"),
            "{e}"
        );
        let only_end = format!("keep\n{END_MARKER}\n");
        assert!(matches!(
            splice(&only_end, "s"),
            Err(SpliceError::Unpaired {
                found: END_MARKER,
                ..
            })
        ));
        let reversed = format!("{END_MARKER}\nx\n{BEGIN_MARKER}\n");
        assert_eq!(splice(&reversed, "s"), Err(SpliceError::OutOfOrder));
        let twice = format!("{}{}", section("a"), section("b"));
        assert_eq!(
            splice(&twice, "s"),
            Err(SpliceError::Repeated(BEGIN_MARKER))
        );

        // Through a file: the error names it, and the file is untouched.
        let dir = std::env::temp_dir().join(format!("octohil-splice-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("BENCH.md");
        std::fs::write(&path, &only_begin).expect("write");
        let e = write_section(&path, &section("f")).expect_err("refused");
        assert!(e.to_string().contains("BENCH.md"), "{e}");
        assert!(check_file(&path).is_err());
        assert_eq!(std::fs::read_to_string(&path).expect("read"), only_begin);
        // A good file is updated in place; a missing one is created.
        std::fs::write(&path, format!("top\n{}bottom\n", section("old"))).expect("write");
        write_section(&path, &section("new")).expect("spliced");
        assert_eq!(
            std::fs::read_to_string(&path).expect("read"),
            format!("top\n{}bottom\n", section("new"))
        );
        let fresh = dir.join("NEW.md");
        let _ = std::fs::remove_file(&fresh);
        write_section(&fresh, &section("x")).expect("created");
        assert_eq!(std::fs::read_to_string(&fresh).expect("read"), section("x"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn dates_are_utc_iso_8601() {
        assert_eq!(utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc(1_767_225_599), "2025-12-31T23:59:59Z");
    }

    #[test]
    fn the_markdown_section_is_wrapped_in_its_markers() {
        let mut r = BenchReport {
            command: "octohil bench --markdown".to_string(),
            seconds: 20.0,
            ..BenchReport::default()
        };
        r.compute_ratios();
        let md = r.to_markdown();
        assert!(md.starts_with(BEGIN_MARKER), "{md}");
        assert!(md.trim_end().ends_with(END_MARKER), "{md}");
        assert!(md.contains("octohil bench --markdown"));
        assert!(md.contains("| cyclictest 1 kHz (20 s) | - |"), "{md}");
        // With nothing measured every ratio is null.
        let v = serde_json::to_value(&r).expect("json");
        for k in [
            "wakeup_p50",
            "wakeup_p90",
            "wakeup_p99",
            "late_share",
            "round_trip",
            "afap_realtime_factor",
            "logger_drops",
        ] {
            assert!(v["ratios"][k].is_null(), "{k}");
        }
    }

    #[test]
    fn the_text_ratios_stay_in_their_column_with_a_spread_beside_them() {
        use super::super::rounds::RoundRatios;
        let round = |p50| RoundRatios {
            ratios: WakeupRatios {
                wakeup_p50: Some(p50),
                ..WakeupRatios::default()
            },
            ..RoundRatios::default()
        };
        let mut r = BenchReport {
            seconds: 20.0,
            rounds: vec![round(1.1), round(1.5), round(1.2)],
            ..BenchReport::default()
        };
        r.compute_ratios();
        let text = r.to_table();
        let rows: Vec<&str> = text
            .lines()
            .skip_while(|l| !l.starts_with("ratio "))
            .take_while(|l| !l.is_empty())
            .collect();
        assert!(
            rows.iter().any(|l| l.contains("1.20 (1.10-1.50)")),
            "{text}"
        );
        // Every value ends where the header's does.
        let end = |l: &str, v: &str| l.find(v).map(|i| i + v.len());
        let at = end(rows[0], "value");
        for l in &rows[1..] {
            let value = if l.contains("null") { "null" } else { "1.50)" };
            assert_eq!(end(l, value), at, "{text}");
        }
        // The markdown has the same rows.
        let md = r.to_markdown();
        assert!(
            md.contains(
                "| wakeup_p50 (1 kHz, executive / cyclictest) | 1.20 (1.10-1.50) | - / - |"
            ),
            "{md}"
        );
    }
}
