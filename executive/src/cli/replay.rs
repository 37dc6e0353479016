//! `octohil replay`: a recorded run flown again from its log (see
//! `executive::replay`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context as _;
use clap::Args;

use executive::report::RunReport;

use super::{finish_trace, open_trace, UsageError};

#[derive(Args, Debug)]
pub(crate) struct ReplayArgs {
    /// The log of the run (`octohil run` or `sim --log`).
    log: PathBuf,
    /// Print one JSON object: the `sim` keys of the replayed run and
    /// `replay` (`cycles`, `identical`, `first_difference`).
    #[arg(long)]
    json: bool,
    /// Write the replayed run's trace (the format of `sim --trace`).
    #[arg(long, value_name = "FILE.csv")]
    trace: Option<PathBuf>,
}

/// Exit 0 when the replay reproduced every logged state, 1 when one
/// differs, 2 when the log cannot be replayed.
pub(crate) fn replay_command(args: &ReplayArgs) -> Result<ExitCode, UsageError> {
    let log = logs::RunLog::read(&args.log).map_err(|e| UsageError(e.into()))?;
    let (_, scenario) = executive::replay::scenario_of(&log)
        .with_context(|| format!("cannot replay {}", args.log.display()))
        .map_err(UsageError)?;
    let free_flight = scenario.kind == executive::config::ScenarioKind::Free;
    let mut trace = open_trace(args.trace.as_deref(), free_flight)?;
    let start = Instant::now();
    let (result, summary) = executive::replay::replay(&scenario, &log.cycles, |c| {
        if let Some(t) = trace.as_mut() {
            t.write(c);
        }
    });
    let wall = start.elapsed().as_secs_f64();
    finish_trace(trace, args.trace.as_deref())?;
    let report = RunReport::of_run(&scenario, &result, wall);
    if args.json {
        let mut v = serde_json::to_value(&report)
            .context("cannot encode the report")
            .map_err(UsageError)?;
        v["replay"] = serde_json::to_value(summary)
            .context("cannot encode the replay")
            .map_err(UsageError)?;
        println!("{v}");
    } else {
        print!("{}", report.to_table());
        println!(
            "replay: {} cycles, {}",
            summary.cycles,
            match summary.first_difference {
                None => "every true state as logged, bit for bit".to_string(),
                Some(d) => format!(
                    "the true state differs first at cycle {} (by {:e} m, {:e} in attitude){}",
                    d.cycle,
                    d.position_m,
                    d.attitude,
                    d.wrench_cycle.map_or(String::new(), |k| format!(
                        ", after the wrench applied at cycle {k}"
                    ))
                ),
            }
        );
    }
    if !log.complete {
        eprintln!(
            "octohil: {} was cut short; replayed its {} readable cycles",
            args.log.display(),
            summary.cycles
        );
    }
    Ok(if summary.identical {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
