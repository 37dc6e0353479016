//! `octohil report`: MCAP logs back into a run's metrics, timings and
//! the paper's figures.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Args;

use executive::report::RunReport;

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
    let reports: Vec<RunReport> = logs_read
        .iter()
        .zip(&args.files)
        .map(|(log, path)| RunReport::of_log(log, path))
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
            print!("{}", r.to_table());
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
