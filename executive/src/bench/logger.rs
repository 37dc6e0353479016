//! The MCAP logger at 10 kHz on a real-time producer: records dropped and
//! the cost of `push` on the producer, as `octohil run`'s cycle thread
//! pushes them.
//!
//! Records come from the paper's scenario (`octohil sim`'s loop, default
//! noise), so the values compress as a run's do, with per-cycle timings
//! filled in.

use std::collections::BTreeMap;
use std::path::PathBuf;

use logs::{Compression, CycleLog, CycleStatus, CycleTiming, Latency, LogOptions, LogSink};
use serde::Serialize;

use super::measure::{MeasureError, PRIORITY};
use crate::config::Config;
use crate::logging::{cycle_log, run_info, TimeBase};
use crate::rt::{
    monotonic_ns, setup_current_thread, sleep_until, DmaLatencyGuard, RealtimeRequest,
};

/// The producer's rate [Hz].
pub const RATE_HZ: u64 = 10_000;

/// The default scenario, checked.
fn scenario() -> Result<crate::config::Scenario, MeasureError> {
    Ok(Config::default().scenario("the default configuration")?)
}

/// The scenario's records (20 s at 1 kHz), with plausible timings.
pub fn scenario_records() -> Result<Vec<CycleLog>, MeasureError> {
    let scenario = scenario()?;
    let time = TimeBase {
        start_unix_ns: 1_765_000_000_000_000_000,
        period_ns: 1_000_000_000 / RATE_HZ,
    };
    let mut out = Vec::with_capacity(usize::try_from(scenario.cycles).unwrap_or(0));
    crate::sim::run(&scenario, |c| {
        let k = c.k;
        let timing = CycleTiming {
            wakeup_ns: Some(20_000 + (k * 7919) % 9_000),
            release_lag_ns: Some(20_000 + (k * 7919) % 9_000),
            state_to_controller_ns: Some(6_000 + (k * 104_729) % 3_000),
            controller_compute_ns: Some(900 + (k * 31) % 400),
            wrench_to_apply_ns: Some(5_000 + (k * 1_299_709) % 2_000),
            cycle_ns: Some(60_000 + (k * 15_485_863) % 20_000),
            round_trip_ns: Some(25_000 + (k * 32_452_843) % 9_000),
            link_round_trip_ns: None,
            link_offset_ns: None,
            plant_link_round_trip_ns: None,
            plant_link_offset_ns: None,
        };
        let publish = time.release(k) + 70_000;
        out.push(cycle_log(
            c,
            (&time, crate::logging::LogDetail::default()),
            publish,
            &timing,
            &CycleStatus::default(),
        ));
    });
    if out.is_empty() {
        return Err(MeasureError::Output {
            what: "logger".to_string(),
            detail: "the scenario gave no records".to_string(),
        });
    }
    Ok(out)
}

/// The run information of a log of `cycles` records at [`RATE_HZ`].
pub fn scenario_info(cycles: u64) -> Result<logs::RunInfo, MeasureError> {
    let mut info = run_info(&scenario()?, "realtime");
    info.rate_hz = RATE_HZ as f64;
    info.planned_cycles = cycles;
    Ok(info)
}

/// One real-time logger run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoggerFigures {
    /// The chunk compression, or `baseline (no logger)`.
    pub compression: &'static str,
    /// The producer's rate [Hz].
    pub rate_hz: u64,
    /// Records pushed.
    pub cycles: u64,
    /// Records dropped because the queue was full (zero is the target).
    pub drops: u64,
    /// The cost of `push` on the producer (one clock read included) [µs].
    pub push: logs::LatencySummary,
    /// Bytes per cycle in the file.
    pub bytes_per_cycle: f64,
}

/// Removes the log file when dropped.
struct TempFile(PathBuf);

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// A producer thread at SCHED_FIFO on `cpu`, released every 100 µs on an
/// absolute schedule for `seconds`, pushes one record per release, as
/// `octohil run`'s cycle thread does. With no compression, the baseline:
/// the same loop with the same timed window left empty and no logger
/// running (two clock reads: the host's own noise in that window).
/// `queue_capacity` is the logger's queue [records], `None` its default.
pub fn real_time(
    records: &[CycleLog],
    compression: Option<Compression>,
    seconds: f64,
    queue_capacity: Option<usize>,
    cpu: usize,
) -> Result<LoggerFigures, MeasureError> {
    if records.is_empty() {
        return Err(MeasureError::Output {
            what: "logger".to_string(),
            detail: "no records to push".to_string(),
        });
    }
    let cycles = ((seconds * RATE_HZ as f64) as u64).max(1);
    let name = compression.map_or("baseline (no logger)", Compression::as_str);
    let path = TempFile(std::env::temp_dir().join(format!(
        "octohil-logger-bench-{}-{}.mcap",
        std::process::id(),
        name.len()
    )));
    let sink = match compression {
        Some(compression) => {
            let options = LogOptions {
                compression,
                queue_capacity: queue_capacity.unwrap_or(logs::writer::QUEUE_CAPACITY),
                ..LogOptions::default()
            };
            Some(LogSink::create(
                &path.0,
                &scenario_info(cycles)?,
                BTreeMap::new(),
                &options,
            )?)
        }
        None => None,
    };
    let push = std::thread::scope(|s| {
        s.spawn(|| {
            let report = setup_current_thread(&RealtimeRequest {
                priority: Some(PRIORITY),
                cpu: Some(cpu),
                lock_memory: true,
            });
            for r in &report.refused {
                eprintln!("octohil bench: logger: refused: {r}");
            }
            // As the executive does: no deep idle states between releases.
            let _dma = DmaLatencyGuard::hold().ok();
            let mut push = Latency::new();
            let period = 1_000_000_000 / RATE_HZ;
            let t0 = monotonic_ns() + 1_000_000;
            for k in 0..cycles {
                sleep_until(t0 + k * period);
                // The record is made before the timed window, as the
                // executive's is (from hot data): the window holds the push.
                let mut r = records[(k as usize) % records.len()];
                r.cycle = k;
                r.log_time_ns = 1_765_000_000_000_000_000 + k * period;
                std::hint::black_box(&r);
                let before = monotonic_ns();
                if let Some(sink) = &sink {
                    sink.push(&r);
                }
                push.record(monotonic_ns() - before);
            }
            push
        })
        .join()
        .map_err(|_| MeasureError::Output {
            what: "logger".to_string(),
            detail: "the producer thread panicked".to_string(),
        })
    })?;
    let stats = match sink {
        Some(s) => s.finish(Vec::new())?,
        None => logs::LogStats::default(),
    };
    Ok(LoggerFigures {
        compression: name,
        rate_hz: RATE_HZ,
        cycles,
        drops: stats.dropped,
        push: push.summary(),
        bytes_per_cycle: stats.bytes as f64 / cycles as f64,
    })
}
