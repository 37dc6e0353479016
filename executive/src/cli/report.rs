//! `octohil report`: MCAP logs back into a run's metrics, timings and
//! the paper's figures.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Args;

use super::UsageError;

#[derive(Args, Debug)]
pub(crate) struct ReportArgs {
    /// The logs; several are overlaid in the plots, as the paper overlays
    /// controllers.
    #[arg(value_name = "FILE.mcap", required = true, num_args = 1..)]
    files: Vec<PathBuf>,
    /// Print JSON: the metrics keys of `sim --json`, plus `timing` and
    /// `misses` as `run --json` prints them; an array for several logs.
    #[arg(long)]
    json: bool,
    /// Write the paper's Figs. 5-10 and the latency percentile plot as PNGs
    /// into DIR.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
}

/// What a log says of its run, in the shape of `sim --json` (and, for logs
/// of `octohil run`, with `run --json`'s `timing` and `misses`).
#[derive(serde::Serialize)]
pub(crate) struct LogReport {
    controller: String,
    noise: String,
    seed: u64,
    formulation: String,
    /// `sim`, `realtime` or `afap`.
    mode: String,
    cycles: u64,
    planned_cycles: u64,
    rate_hz: f64,
    duration_s: f64,
    /// False when the file ends early (a killed run).
    complete_file: bool,
    #[serde(flatten)]
    metrics: logs::Metrics,
    #[serde(skip_serializing_if = "Option::is_none")]
    timing: Option<logs::TimingSummary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    misses: Option<logs::Misses>,
    events: Vec<logs::EventRecord>,
    log: String,
}

impl LogReport {
    fn new(log: &logs::RunLog, path: &std::path::Path) -> Self {
        let cycles = log.cycles.len() as u64;
        let i = &log.info;
        let completed = log.complete && cycles == i.planned_cycles;
        let timed = i.has_timing();
        Self {
            controller: i.controller.clone(),
            noise: i.noise.clone(),
            seed: i.seed,
            formulation: i.formulation.clone(),
            mode: i.mode.clone(),
            cycles,
            planned_cycles: i.planned_cycles,
            rate_hz: i.rate_hz,
            duration_s: i.planned_cycles as f64 / i.rate_hz,
            complete_file: log.complete,
            metrics: log.metrics(completed),
            timing: timed.then(|| log.timings().summary()),
            misses: timed.then(|| log.misses()),
            events: log.events.clone(),
            log: path.display().to_string(),
        }
    }

    fn print(&self) {
        let m = &self.metrics;
        println!(
            "{}: {} | {} | noise {} (seed {}) | {} of {} cycles at {} Hz{}",
            self.log,
            self.controller,
            self.mode,
            self.noise,
            self.seed,
            self.cycles,
            self.planned_cycles,
            self.rate_hz,
            if self.complete_file {
                ""
            } else {
                " | file cut short"
            }
        );
        let f = |x: Option<f64>| x.map_or("N/A".to_string(), |v| format!("{v:.4}"));
        println!(
            "position: OS {:.4} m, ST {} s, SSE {} m, AFV {:.4} N²",
            m.position.overshoot_m,
            f(m.position.settling_time_s),
            f(m.position.steady_state_error_m),
            m.position.force_variance_sum
        );
        println!(
            "attitude: OS {:.4}, ST {} s, SSE {}, ATV {:.4e} N²m²",
            m.attitude.overshoot,
            f(m.attitude.settling_time_s),
            f(m.attitude.steady_state_error),
            m.attitude.torque_variance_sum
        );
        if let (Some(t), Some(x)) = (&self.timing, &self.misses) {
            let us = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
            for (name, l) in [
                ("wakeup", &t.wakeup),
                ("round_trip", &t.round_trip),
                ("cycle", &t.cycle),
            ] {
                println!(
                    "{name} [us]: p50 {} p99 {} max {} ({} values)",
                    us(l.p50_us),
                    us(l.p99_us),
                    us(l.max_us),
                    l.count
                );
            }
            println!(
                "misses: host_late {} controller_late {} non_finite {} out_of_limit {} fallback_applied {}",
                x.host_late, x.controller_late, x.non_finite, x.out_of_limit, x.fallback_applied
            );
        }
        for e in &self.events {
            println!("event at cycle {}: {} ({})", e.cycle, e.kind, e.detail);
        }
    }
}

pub(crate) fn report_command(args: &ReportArgs) -> Result<ExitCode, UsageError> {
    let mut logs_read = Vec::new();
    for path in &args.files {
        let log = logs::RunLog::read(path).map_err(|e| UsageError(e.into()))?;
        if !log.complete {
            eprintln!(
                "octohil: {} ends early (a run that was killed?): read {} cycles up to its last complete chunk",
                path.display(),
                log.cycles.len()
            );
        }
        logs_read.push(log);
    }
    let reports: Vec<LogReport> = logs_read
        .iter()
        .zip(&args.files)
        .map(|(log, path)| LogReport::new(log, path))
        .collect();
    if args.json {
        let json = if let [one] = reports.as_slice() {
            serde_json::to_string(one)
        } else {
            serde_json::to_string(&reports)
        }
        .context("cannot encode the report")
        .map_err(UsageError)?;
        println!("{json}");
    } else {
        for r in &reports {
            r.print();
        }
    }
    if let Some(dir) = &args.plots {
        let labels = plot_labels(&logs_read, &args.files);
        let runs: Vec<logs::plots::Labelled<'_>> = logs_read
            .iter()
            .zip(&labels)
            .map(|(log, label)| logs::plots::Labelled { label, log })
            .collect();
        let written = logs::plots::write_all(dir, &runs).map_err(|e| UsageError(e.into()))?;
        for p in written {
            eprintln!("octohil: wrote {}", p.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Legend names: the controller, and the file's name where two logs share a
/// controller.
fn plot_labels(logs_read: &[logs::RunLog], files: &[PathBuf]) -> Vec<String> {
    logs_read
        .iter()
        .zip(files)
        .map(|(log, path)| {
            let name = &log.info.controller;
            let shared = logs_read
                .iter()
                .filter(|l| &l.info.controller == name)
                .count()
                > 1;
            if shared {
                let stem = path
                    .file_stem()
                    .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
                format!("{name} ({stem})")
            } else {
                name.to_uppercase()
            }
        })
        .collect()
}
