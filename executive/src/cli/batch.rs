//! `octohil sweep` and `octohil compare`: Tables 4-6, many runs spread over
//! the cores.

use std::process::ExitCode;

use anyhow::Context as _;
use clap::Args;

use executive::batch;
use executive::config::NoisePreset;
use executive::paper::PaperTables;

use super::{RunOptions, UsageError};

#[derive(Args, Debug)]
pub(crate) struct BatchArgs {
    #[command(flatten)]
    run: RunOptions,
    /// Print `{"rows":[{"id","params","metrics"}, ...]}` instead of markdown.
    #[arg(long)]
    json: bool,
    /// Worker threads [default: the number of cores].
    #[arg(long)]
    jobs: Option<usize>,
}

pub(crate) fn batch_command(args: &BatchArgs, sweep: bool) -> Result<ExitCode, UsageError> {
    let (config, source) = args.run.config().map_err(UsageError)?;
    // Check the base configuration once, so its errors name it and not a row.
    config.scenario(&source).map_err(|e| UsageError(e.into()))?;
    let rows = if sweep {
        batch::sweep_rows(&config)
    } else {
        // Both noise levels unless the user chose one.
        let noise = match args.run.noise {
            Some(n) => vec![n],
            None => vec![NoisePreset::Off, NoisePreset::Default],
        };
        batch::compare_rows(&config, &noise)
    };
    let threads = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let results = batch::run_rows(&rows, threads, &source).map_err(|e| UsageError(e.into()))?;
    if args.json {
        let json = batch::to_json(&results)
            .context("cannot encode the rows")
            .map_err(UsageError)?;
        println!("{json}");
    } else {
        let paper = PaperTables::load()
            .context("embedded paper tables")
            .map_err(UsageError)?;
        let table = if sweep {
            batch::sweep_markdown(&results, &paper)
        } else {
            batch::compare_markdown(&results, &paper)
        };
        print!("{table}");
    }
    Ok(ExitCode::SUCCESS)
}
