//! `octohil sim`: the scenario in one process, as fast as possible.

use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context as _;
use clap::Args;
use std::path::PathBuf;

use executive::cycle::Outcome;
use executive::logging;
use executive::report::RunReport;
use executive::sim;

use super::{finish_trace, open_trace, scheduled, FaultFlag, RunOptions, UsageError};

#[derive(Args, Debug)]
pub(crate) struct SimArgs {
    #[command(flatten)]
    run: RunOptions,
    /// Print exactly one JSON object on stdout instead of the table.
    #[arg(long)]
    json: bool,
    /// Write one CSV row per cycle: t, r_BD, p_BD (true, body frame), applied f, tau.
    #[arg(long, value_name = "FILE.csv")]
    trace: Option<PathBuf>,
    /// Write every cycle to an MCAP log (open it in Foxglove, or `octohil report`).
    #[arg(long, value_name = "FILE.mcap")]
    log: Option<PathBuf>,
    /// A scheduled fault, after the configuration's [[faults]] (repeatable):
    /// rotor:R:EFFICIENCY@AT[-UNTIL], wind:VX,VY,VZ[:SEVERITY]@AT[-UNTIL]
    /// or sensor:pose:MODE[:VALUE]@AT[-UNTIL].
    #[arg(long, value_name = "SPEC")]
    fault: Vec<FaultFlag>,
}

impl SimArgs {
    /// The configuration with the flags applied, `--fault`s included.
    fn config(&self) -> Result<(executive::config::Config, String), UsageError> {
        if self
            .fault
            .iter()
            .any(|f| matches!(f, FaultFlag::Process(_)))
        {
            return Err(UsageError(anyhow::anyhow!(
                "sim runs in one process: nan@K, exit@K and the like are run's testing switches; a scheduled fault is rotor:... or wind:..."
            )));
        }
        let (mut config, source) = self.run.config().map_err(UsageError)?;
        config.faults.extend(scheduled(&self.fault));
        Ok((config, source))
    }
}

pub(crate) fn sim_command(args: &SimArgs) -> Result<ExitCode, UsageError> {
    let (config, source) = args.config()?;
    let scenario = config
        .scenario(&format!("{source} (with command-line flags)"))
        .map_err(|e| UsageError(e.into()))?;
    if scenario.kind == executive::config::ScenarioKind::Free {
        return Err(UsageError(anyhow::anyhow!(
            "[scenario] kind = \"free\" needs a board that flies itself: octohil run --controller-link mavlink+..."
        )));
    }
    let mut trace = open_trace(args.trace.as_deref(), false)?;
    let log = match &args.log {
        Some(p) => Some(
            logging::OfflineLog::open(p, &scenario, &config).map_err(|e| UsageError(e.into()))?,
        ),
        None => None,
    };
    let start = Instant::now();
    let result = sim::run(&scenario, |c| {
        if let Some(t) = trace.as_mut() {
            t.write(c);
        }
        if let Some(l) = &log {
            l.push(c);
        }
    });
    let wall = start.elapsed().as_secs_f64();
    finish_trace(trace, args.trace.as_deref())?;
    let report = RunReport::of_run(&scenario, &result, wall)
        .with_log_and_memory(args.log.as_deref(), executive::rt::host::peak_rss_kib());
    if let (Some(l), Some(p)) = (log, &args.log) {
        let summary = report.to_json().ok();
        l.finish(summary).map_err(|e| UsageError(e.into()))?;
        eprintln!("octohil: log written to {}", p.display());
    }
    if args.json {
        let json = report
            .to_json()
            .context("cannot encode the report")
            .map_err(UsageError)?;
        println!("{json}");
    } else {
        print!("{}", report.to_table());
    }
    if let Outcome::Diverged { cycle, why } = result.outcome {
        eprintln!(
            "octohil: the run diverged at cycle {cycle}: {}",
            why.reason()
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
