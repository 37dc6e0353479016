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
    /// Fly the log's scenario (its configuration, seed and start) again
    /// with this controller instead: a what-if on a recorded run. With
    /// `--open-loop`, the controller fed the recorded states.
    #[arg(long, value_name = "NAME")]
    controller: Option<executive::config::LawName>,
    /// Feed the recorded measured states to the controller (the log's, or
    /// `--controller`) and report how far its wrench is from the recorded
    /// one, per cycle summarised (`open_loop` in `--json`); exit 1 when any
    /// differs. Works on a plant board's log too.
    #[arg(long)]
    open_loop: bool,
    /// No status line on the terminal (there is none anyway when stderr is
    /// not a terminal).
    #[arg(long)]
    quiet: bool,
}

/// Exit 0 when the replay reproduced every logged state, 1 when one
/// differs, 2 when the log cannot be replayed.
pub(crate) fn replay_command(args: &ReplayArgs) -> Result<ExitCode, UsageError> {
    let log = logs::RunLog::read(&args.log).map_err(|e| UsageError(e.into()))?;
    let cannot = || format!("cannot replay {}", args.log.display());
    if args.open_loop {
        return open_loop(args, &log);
    }
    let (config, scenario) = executive::replay::scenario_of(&log)
        .with_context(cannot)
        .map_err(UsageError)?;
    if let Some(law) = args.controller {
        let scenario = executive::replay::scenario_with(&config, Some(law))
            .with_context(cannot)
            .map_err(UsageError)?;
        return refly(args, &scenario, law);
    }
    let free_flight = scenario.kind == executive::config::ScenarioKind::Free;
    let mut trace = open_trace(args.trace.as_deref(), free_flight)?;
    let progress = std::sync::Arc::new(executive::progress::Progress::default());
    let total = log.cycles.len() as u64;
    let status = executive::progress::StatusLine::start(
        std::sync::Arc::clone(&progress),
        Box::new(move |c, t| executive::progress::replay_line(total, c, t)),
        args.quiet,
    );
    let start = Instant::now();
    let (result, summary) = executive::replay::replay(&scenario, &log.cycles, |c| {
        progress.add_cycles(1);
        if let Some(t) = trace.as_mut() {
            t.write(c);
        }
    });
    let wall = start.elapsed().as_secs_f64();
    drop(status);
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

/// `replay --open-loop`: the controller fed the recorded states.
fn open_loop(args: &ReplayArgs, log: &logs::RunLog) -> Result<ExitCode, UsageError> {
    let config = executive::replay::config_of(log)
        .with_context(|| format!("cannot replay {}", args.log.display()))
        .map_err(UsageError)?;
    let scenario = executive::replay::scenario_with(&config, args.controller)
        .map_err(|e| UsageError(e.into()))?;
    let s = executive::replay::open_loop(&scenario, &log.cycles);
    if args.json {
        let v = serde_json::json!({
            "controller": scenario.law.as_str(),
            "open_loop": s,
        });
        println!("{v}");
    } else {
        println!(
            "open loop, {} against the log: {} cycles fed, {} compared (the rest were fallbacks); {}; largest difference {:e} N, {:e} N·m, mean {:e} N, {:e} N·m",
            scenario.law.as_str(),
            s.cycles,
            s.compared,
            s.first_difference.map_or("every wrench as recorded, bit for bit".to_string(), |k| {
                format!("{} differ, the first at cycle {k}", s.differing)
            }),
            s.max_force_n,
            s.max_torque_nm,
            s.mean_force_n,
            s.mean_torque_nm
        );
    }
    Ok(if s.identical {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// `replay --controller NAME`: the log's scenario flown again with NAME.
fn refly(
    args: &ReplayArgs,
    scenario: &executive::config::Scenario,
    law: executive::config::LawName,
) -> Result<ExitCode, UsageError> {
    let mut trace = open_trace(args.trace.as_deref(), false)?;
    let start = Instant::now();
    let result = executive::sim::run(scenario, |c| {
        if let Some(t) = trace.as_mut() {
            t.write(c);
        }
    });
    let wall = start.elapsed().as_secs_f64();
    finish_trace(trace, args.trace.as_deref())?;
    let report = RunReport::of_run(scenario, &result, wall);
    if args.json {
        let mut v = serde_json::to_value(&report)
            .context("cannot encode the report")
            .map_err(UsageError)?;
        v["refly"] = serde_json::json!({ "controller": law.as_str(), "log": args.log });
        println!("{v}");
    } else {
        print!("{}", report.to_table());
    }
    Ok(ExitCode::SUCCESS)
}
