//! `octohil bench`: the executive measured against this host's own limits,
//! in one go, one thing at a time.
//!
//! In order, never two at once (on a 2-vCPU VM a second load would be the
//! measurement):
//!
//! 1. in `--rounds` interleaved rounds ([`rounds`]): cyclictest at 1 kHz,
//!    the executive in real time at 1 kHz (`octohil run --json`) and the
//!    executive with the spinning release, with the same priority
//!    ([`PRIORITY`]), CPU (the last) and period; then cyclictest and the
//!    executive at 10 kHz for half the time; the ratios are medians over
//!    the rounds, with their spreads;
//! 2. a raw iceoryx2 round trip between two processes in the executive's
//!    wake-up mode (and, for reference, with one long wait), against the
//!    executive's state -> controller -> wrench round trip of step 1;
//! 3. `octohil run --afap`: the real-time factor, the median of a few runs;
//! 4. the paper's scenario flown in this process as `campaign run` flies
//!    it ([`campaign`]): the time of a run on one thread, and runs a second
//!    per core with every core busy;
//! 5. the logger at 10 kHz on a SCHED_FIFO producer: drops and push cost.
//!
//! It then divides the executive's figures by the references'.
//!
//! **Owns** the measuring (spawning cyclictest, the echo process and the
//! executive runs, and reading their output), the arithmetic of figures and
//! ratios ([`stats`]) and the three outputs ([`report`]).
//! **Must not** change the executive to measure it: the executive runs as a
//! user runs it, from the `octohil` binary whose path it is given; nor run
//! two measurements at once; nor abort the whole bench for one failed
//! measurement (that one's figures are `null`, with the reason on stderr
//! and in `errors`). `cargo bench --bench realtime` and `--bench logger`
//! are thin wrappers over this module.

pub mod campaign;
pub mod cyclictest;
pub mod executive;
pub mod logger;
pub mod measure;
pub mod report;
pub mod round_trip;
pub mod rounds;
pub mod stats;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub use self::measure::{cpu, MeasureError, PRIORITY};
use self::report::BenchReport;
use crate::rt::DmaLatencyGuard;

/// `run --afap` runs whose median is the real-time factor; a short bench
/// (`--seconds` under [`QUICK_SECONDS`]) runs one.
pub const AFAP_RUNS: usize = 3;

/// In-process runs of the paper's scenario for the campaign's figures,
/// on one thread and then on each core.
const CAMPAIGN_RUNS: usize = 51;

/// Below this `--seconds`, the bench is a quick look: one `--afap` run.
pub const QUICK_SECONDS: f64 = 5.0;

/// The default duration of each real-time measurement at 1 kHz [s].
pub const DEFAULT_SECONDS: f64 = 20.0;

/// A bench that cannot run or report.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// `--seconds` out of range.
    #[error("--seconds must be a finite number of seconds greater than 0, got {0}")]
    Seconds(f64),
    /// `--rounds` out of range.
    #[error("--rounds must be 1 to 50, got {0}")]
    Rounds(usize),
    /// The `octohil` binary to measure.
    #[error("cannot find the octohil binary to measure: {0}")]
    Exe(std::io::Error),
    /// The JSON could not be encoded.
    #[error("cannot encode the report: {0}")]
    Json(#[from] serde_json::Error),
    /// `--write` failed.
    #[error("--write {0}")]
    Write(#[from] report::WriteError),
}

/// What to measure with.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchOptions {
    /// The `octohil` binary: runs the executive and the echo side.
    pub exe: PathBuf,
    /// Duration of each real-time measurement at 1 kHz [s]; 10 kHz: half.
    pub seconds: f64,
    /// `run --afap` runs.
    pub afap_runs: usize,
    /// Interleaved rounds of cyclictest and the executive.
    pub rounds: usize,
    /// The command line, for the report.
    pub command: String,
}

impl BenchOptions {
    /// Checks `seconds` (finite, > 0) and `rounds` (1 to 50).
    pub fn new(
        exe: PathBuf,
        seconds: f64,
        rounds: usize,
        command: String,
    ) -> Result<Self, BenchError> {
        if !seconds.is_finite() || seconds <= 0.0 {
            return Err(BenchError::Seconds(seconds));
        }
        if !(1..=50).contains(&rounds) {
            return Err(BenchError::Rounds(rounds));
        }
        Ok(Self {
            exe,
            seconds,
            afap_runs: if seconds < QUICK_SECONDS {
                1
            } else {
                AFAP_RUNS
            },
            rounds,
            command,
        })
    }
}

/// What `octohil bench` prints on stdout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// The human-readable table.
    Table,
    /// Exactly one JSON object.
    Json,
    /// The markdown section for BENCHMARKS.md, with its markers.
    Markdown,
}

/// Keeps a measurement's figures, or its error (printed on stderr now and
/// kept in the report).
fn keep<T>(errors: &mut Vec<String>, name: &str, r: Result<T, MeasureError>) -> Option<T> {
    match r {
        Ok(v) => {
            eprintln!("octohil bench: {name}: done");
            Some(v)
        }
        Err(e) => {
            let line = format!("{name}: {e}");
            eprintln!("octohil bench: {line}");
            errors.push(line);
            None
        }
    }
}

/// What one round measures, in its order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    Cyclictest,
    Executive(executive::Mode),
}

/// Round `i`: at 1 kHz cyclictest, the executive and the spinning executive,
/// at 10 kHz cyclictest and the executive, each for its share of the
/// seconds; odd rounds in the reverse order.
fn measure_round(
    options: &BenchOptions,
    i: usize,
    have_cyclictest: bool,
    cpu: usize,
    errors: &mut Vec<String>,
) -> rounds::Round {
    let mut round = rounds::Round::default();
    let n = options.rounds as f64;
    for rate in [1000u32, 10_000] {
        let secs = if rate == 1000 {
            options.seconds
        } else {
            options.seconds / 2.0
        } / n;
        let period_us = 1_000_000 / u64::from(rate);
        let plain = executive::Mode {
            spin_us: 0,
            poll_us: 0,
        };
        let mut sides = vec![Side::Cyclictest, Side::Executive(plain)];
        if rate == 1000 {
            let spin = executive::Mode {
                spin_us: rounds::SPIN_US,
                ..plain
            };
            sides.push(Side::Executive(spin));
            sides.push(Side::Executive(executive::Mode {
                poll_us: rounds::POLL_US,
                ..spin
            }));
        }
        if i % 2 == 1 {
            sides.reverse();
        }
        for side in sides {
            let round_no = i + 1;
            match side {
                Side::Cyclictest if have_cyclictest => {
                    let name = format!("round {round_no}: cyclictest {rate} Hz, {secs} s");
                    eprintln!("octohil bench: {name} ...");
                    let loops = (secs * f64::from(rate)).round().max(1.0) as u64;
                    let ct = keep(errors, &name, cyclictest::measure(period_us, loops, cpu));
                    if rate == 1000 {
                        round.cyclictest_1000hz = ct;
                    } else {
                        round.cyclictest_10000hz = ct;
                    }
                }
                Side::Cyclictest => {}
                Side::Executive(mode) => {
                    let mut flags = String::new();
                    if mode.spin_us > 0 {
                        let _ = write!(flags, ", --spin-us {}", mode.spin_us);
                    }
                    if mode.poll_us > 0 {
                        let _ = write!(flags, ", --poll-us {}", mode.poll_us);
                    }
                    let name = format!("round {round_no}: executive {rate} Hz{flags}, {secs} s");
                    eprintln!("octohil bench: {name} ...");
                    let ex = keep(
                        errors,
                        &name,
                        executive::realtime(&options.exe, rate, secs, cpu, mode),
                    );
                    match (rate, mode.spin_us, mode.poll_us) {
                        (1000, 0, _) => round.executive_1000hz = ex,
                        (1000, _, 0) => round.executive_spin_1000hz = ex,
                        (1000, _, _) => round.executive_polled_1000hz = ex,
                        _ => round.executive_10000hz = ex,
                    }
                }
            }
        }
    }
    round
}

/// Measures everything, one thing at a time, and computes the ratios.
/// Progress goes to stderr.
#[must_use]
pub fn measure(options: &BenchOptions) -> BenchReport {
    let cpu = cpu();
    let s = options.seconds;
    let mut r = BenchReport {
        machine: report::Machine::this_host(cpu, PRIORITY),
        command: options.command.clone(),
        seconds: s,
        ..BenchReport::default()
    };
    let mut errors = Vec::new();
    // No deep idle states while measuring (cyclictest and the executive ask
    // for this too; holding it throughout keeps every step alike).
    let _dma = DmaLatencyGuard::hold().ok();
    let have_cyclictest = match cyclictest::ensure() {
        Ok(()) => true,
        Err(e) => {
            eprintln!("octohil bench: {e}; its figures and the ratios over them will be null");
            errors.push(format!("cyclictest: {e}"));
            false
        }
    };
    let step = |name: &str| eprintln!("octohil bench: {name} ...");
    let mut each = Vec::with_capacity(options.rounds);
    for i in 0..options.rounds {
        each.push(measure_round(options, i, have_cyclictest, cpu, &mut errors));
    }
    let median = rounds::median_round(&each).copied().unwrap_or_default();
    r.cyclictest_1000hz = median.cyclictest_1000hz;
    r.executive_1000hz = median.executive_1000hz;
    r.executive_round_trip = median.executive_1000hz.map(|e| e.round_trip);
    r.executive_spin_1000hz = median.executive_spin_1000hz;
    r.executive_polled = median.executive_polled_1000hz;
    r.poll_us = rounds::POLL_US;
    r.cyclictest_10000hz = median.cyclictest_10000hz;
    r.executive_10000hz = median.executive_10000hz;
    r.rounds = each.iter().map(rounds::Round::ratios).collect();
    r.spin_us = rounds::SPIN_US;
    let samples = ((s / 2.0) * 1000.0).round().max(1.0) as u64;
    for (wait, name) in [
        (
            round_trip::Wait::Deadline,
            "raw iceoryx2 round trip, waits bounded by 0.8 T",
        ),
        (
            round_trip::Wait::Long,
            "raw iceoryx2 round trip, one long wait",
        ),
        (
            round_trip::Wait::Polled,
            "raw iceoryx2 round trip, polled hops on two CPUs",
        ),
    ] {
        step(name);
        let f = keep(
            &mut errors,
            name,
            round_trip::measure(&options.exe, 1_000_000, samples, wait, cpu),
        );
        match wait {
            round_trip::Wait::Deadline => r.raw_round_trip = f,
            round_trip::Wait::Long => r.raw_round_trip_long_wait = f,
            round_trip::Wait::Polled => r.raw_round_trip_polled = f,
        }
    }
    let name = format!("run --afap, {} runs", options.afap_runs);
    step(&name);
    r.afap = keep(
        &mut errors,
        &name,
        executive::afap(&options.exe, options.afap_runs),
    );
    let runs = if s < QUICK_SECONDS { 5 } else { CAMPAIGN_RUNS };
    let name = format!("campaign, {runs} runs a thread");
    step(&name);
    r.campaign = keep(&mut errors, &name, campaign::measure(runs));
    let name = format!("logger {} kHz, {} s", logger::RATE_HZ / 1000, s / 2.0);
    step(&name);
    r.logger = keep(
        &mut errors,
        &name,
        logger::scenario_records().and_then(|records| {
            logger::real_time(&records, Some(logs::Compression::Zstd), s / 2.0, None, cpu)
        }),
    );
    r.errors = errors;
    r.compute_ratios();
    r
}

/// `octohil bench`: measures, prints `format` on stdout, and with `write`
/// splices the markdown section into that file.
pub fn bench_main(
    options: &BenchOptions,
    format: Format,
    write: Option<&Path>,
) -> Result<(), BenchError> {
    // A file whose markers are broken fails now, not after the measuring.
    if let Some(path) = write {
        report::check_file(path)?;
    }
    let report = measure(options);
    // The file first: a broken file is reported before stdout is used.
    if let Some(path) = write {
        report::write_section(path, &report.to_markdown())?;
        eprintln!("octohil bench: wrote the section into {}", path.display());
    }
    match format {
        Format::Json => println!("{}", serde_json::to_string(&report)?),
        Format::Markdown => print!("{}", report.to_markdown()),
        Format::Table => print!("{}", report.to_table()),
    }
    Ok(())
}

/// The command line of this process, for the report.
#[must_use]
pub fn command_line() -> String {
    let mut words = vec!["octohil".to_string()];
    words.extend(std::env::args().skip(1));
    words.join(" ")
}

#[cfg(test)]
mod tests {
    use super::measure::output_within;
    use super::*;
    use std::process::Command;
    use std::time::Duration;

    #[test]
    fn seconds_must_be_finite_and_positive() {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let e = BenchOptions::new(PathBuf::from("octohil"), bad, 5, String::new())
                .expect_err("refused");
            assert!(e.to_string().contains("--seconds"), "{e}");
        }
        let ok = BenchOptions::new(PathBuf::from("octohil"), 0.5, 1, String::new()).expect("ok");
        assert_eq!((ok.seconds, ok.afap_runs), (0.5, 1));
        let ok = BenchOptions::new(PathBuf::from("octohil"), 20.0, 5, String::new()).expect("ok");
        assert_eq!(ok.afap_runs, AFAP_RUNS);
        for bad in [0, 51] {
            let e = BenchOptions::new(PathBuf::from("octohil"), 1.0, bad, String::new())
                .expect_err("refused");
            assert!(e.to_string().contains("--rounds"), "{e}");
        }
    }

    #[test]
    fn a_hung_process_is_killed() {
        let e = output_within(
            Command::new("sleep").arg("10"),
            "sleep",
            Duration::from_millis(100),
        )
        .expect_err("timed out");
        assert!(matches!(e, MeasureError::Timeout { .. }), "{e}");
    }
}
