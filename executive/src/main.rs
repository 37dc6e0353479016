//! `octohil`: the command-line tool of the octorotor HIL bridge.
//!
//! Thin: it parses arguments, loads the configuration, calls the library and
//! prints. Exit codes: 0 a completed run, 1 a diverged run, 2 a usage or
//! configuration error (and any other failure, such as an unwritable trace).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context as _;
use clap::{Args, Parser, Subcommand};

use executive::batch;
use executive::config::{default_toml, Config, LawName, NoisePreset, Scenario};
use executive::paper::PaperTables;
use executive::report::{SimReport, TraceWriter};
use executive::sim::{self, Outcome};

/// Open hardware-in-the-loop bridge for a coaxial octorotor: the paper's
/// twistor model and its FDSM, LSM, FSM and PD controllers.
#[derive(Parser, Debug)]
#[command(name = "octohil", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run the paper's scenario in one process, as fast as possible, and
    /// print its tracking metrics (Tables 4-6).
    Sim(SimArgs),
    /// Table 4: FDSM with one parameter changed at a time, and extra rows,
    /// next to the paper's figures.
    Sweep(BatchArgs),
    /// Tables 5-6: the four controllers, with and without noise, next to the
    /// paper's figures.
    Compare(BatchArgs),
    /// Work with configuration files.
    Config(ConfigArgs),
}

#[derive(Args, Debug)]
struct BatchArgs {
    #[command(flatten)]
    run: RunOptions,
    /// Print `{"rows":[{"id","params","metrics"}, ...]}` instead of markdown.
    #[arg(long)]
    json: bool,
    /// Worker threads [default: the number of cores].
    #[arg(long)]
    jobs: Option<usize>,
}

/// Options every scenario run takes; each overrides the configuration file.
#[derive(Args, Debug, Clone, Default)]
pub struct RunOptions {
    /// Control law [default: fdsm, or the config's controller.law].
    #[arg(long, value_enum)]
    controller: Option<LawName>,
    /// Measurement noise preset [default: default, the MATH.md D17 levels].
    #[arg(long, value_enum)]
    noise: Option<NoisePreset>,
    /// Noise seed [default: 2025].
    #[arg(long)]
    seed: Option<u64>,
    /// Control and integration rate in Hz [default: 1000].
    #[arg(long)]
    rate: Option<f64>,
    /// Run length in seconds [default: 20].
    #[arg(long)]
    duration: Option<f64>,
    /// TOML file overriding the embedded defaults (see `octohil config --print-default`).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct SimArgs {
    #[command(flatten)]
    run: RunOptions,
    /// Print exactly one JSON object on stdout instead of the table.
    #[arg(long)]
    json: bool,
    /// Write one CSV row per cycle: t, r_BD, p_BD (true, body frame), applied f, tau.
    #[arg(long, value_name = "FILE.csv")]
    trace: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct ConfigArgs {
    /// Print the embedded defaults as a commented TOML file.
    #[arg(long)]
    print_default: bool,
    /// Check a configuration file and report the first problem.
    #[arg(long, value_name = "FILE")]
    check: Option<PathBuf>,
}

/// A failure that is the user's to fix: exit code 2.
#[derive(Debug)]
struct UsageError(anyhow::Error);

impl RunOptions {
    /// The configuration: the file (or defaults) with the flags applied.
    fn config(&self) -> anyhow::Result<(Config, String)> {
        let (mut config, source) = match &self.config {
            Some(path) => (Config::load(path)?, path.display().to_string()),
            None => (Config::default(), "<defaults>".to_string()),
        };
        if let Some(c) = self.controller {
            config.controller.law = c;
        }
        if let Some(n) = self.noise {
            config.scenario.noise = n;
        }
        if let Some(s) = self.seed {
            config.scenario.seed = s;
        }
        if let Some(r) = self.rate {
            config.scenario.rate_hz = r;
        }
        if let Some(d) = self.duration {
            config.scenario.duration_s = d;
        }
        Ok((config, source))
    }

    fn scenario(&self) -> anyhow::Result<Scenario> {
        let (config, source) = self.config()?;
        let label = if self.config.is_some() {
            format!("{source} (with command-line flags)")
        } else {
            "<command line>".to_string()
        };
        Ok(config.scenario(&label)?)
    }
}

fn sim_command(args: &SimArgs) -> Result<ExitCode, UsageError> {
    let scenario = args.run.scenario().map_err(UsageError)?;
    let mut trace = match &args.trace {
        Some(path) => Some(
            TraceWriter::create(path)
                .with_context(|| format!("cannot create trace file {}", path.display()))
                .map_err(UsageError)?,
        ),
        None => None,
    };
    let start = Instant::now();
    let result = sim::run(&scenario, |c| {
        if let Some(t) = trace.as_mut() {
            t.write(c);
        }
    });
    let wall = start.elapsed().as_secs_f64();
    if let (Some(t), Some(path)) = (trace, &args.trace) {
        t.finish()
            .with_context(|| format!("cannot write trace file {}", path.display()))
            .map_err(UsageError)?;
    }
    let report = SimReport::new(&scenario, &result, wall);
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

fn batch_command(args: &BatchArgs, sweep: bool) -> Result<ExitCode, UsageError> {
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

fn config_command(args: &ConfigArgs) -> Result<ExitCode, UsageError> {
    if let Some(path) = &args.check {
        Config::load(path).map_err(|e| UsageError(e.into()))?;
        eprintln!("{}: ok", path.display());
        return Ok(ExitCode::SUCCESS);
    }
    if args.print_default {
        print!("{}", default_toml());
        return Ok(ExitCode::SUCCESS);
    }
    Err(UsageError(anyhow::anyhow!(
        "say what to do: `octohil config --print-default` or `octohil config --check FILE`"
    )))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Sim(a) => sim_command(a),
        Command::Sweep(a) => batch_command(a, true),
        Command::Compare(a) => batch_command(a, false),
        Command::Config(a) => config_command(a),
    };
    match result {
        Ok(code) => code,
        Err(UsageError(e)) => {
            eprintln!("octohil: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
