//! `octohil`: the command-line tool of the octorotor HIL bridge.
//!
//! Thin: it parses arguments, loads the configuration, calls the library and
//! prints. Exit codes: 0 a completed run; 1 a diverged run, or a `run`
//! stopped by its policy, a dead role or divergence; 2 a usage or
//! configuration error (and any other failure, such as an unwritable trace);
//! 130 and 143 a `run` stopped by SIGINT and SIGTERM.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context as _;
use clap::{Args, Parser, Subcommand};

use executive::batch;
use executive::config::{
    default_toml, Config, FormulationName, LawName, NoisePreset, Policy, Scenario,
};
use executive::cycle::{CycleRecord, Outcome};
use executive::logging;
use executive::paper::PaperTables;
use executive::report::{SimReport, TraceWriter};
use executive::run::{self, role::options::Fault};
use executive::sim;

/// Counts the cycle threads' allocations (see `alloc_count`).
#[global_allocator]
static ALLOCATOR: executive::rt::alloc_count::CountingAllocator =
    executive::rt::alloc_count::CountingAllocator;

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
    /// The main job: the scenario in real time, with the plant and the
    /// controller as separate processes over iceoryx2 shared memory.
    Run(RunArgs),
    /// (Started by `run`.) The plant process.
    #[command(hide = true)]
    Plant(RoleArgs),
    /// (Started by `run`.) The controller process.
    #[command(hide = true)]
    Controller(RoleArgs),
    /// A flight board, emulated: one side of the loop behind the octolink
    /// protocol on a serial link or a new pseudo-terminal (`--link pty`,
    /// whose path is the first line on stdout). Serves runs until stopped.
    Board(BoardArgs),
    /// Table 4: FDSM with one parameter changed at a time, and extra rows,
    /// next to the paper's figures.
    Sweep(BatchArgs),
    /// Tables 5-6: the four controllers, with and without noise, next to the
    /// paper's figures.
    Compare(BatchArgs),
    /// Read MCAP logs back: the tracking metrics, timing and misses of the
    /// runs that wrote them, and the paper's figures as PNGs.
    Report(ReportArgs),
    /// Work with configuration files.
    Config(ConfigArgs),
    /// Measure this host: the executive next to cyclictest and a raw
    /// iceoryx2 round trip, with the ratios; `run --afap` and the logger.
    ///
    /// One thing at a time: cyclictest then the executive in real time at
    /// 1 kHz, the same at 10 kHz, a raw iceoryx2 round trip in the
    /// executive's wake-up mode, `run --afap` (median of 3 runs; 1 run when
    /// --seconds is under 5), the logger at 10 kHz. Real-time measurements
    /// run SCHED_FIFO 80 on the last CPU.
    Bench(BenchArgs),
    /// (Started by `bench`.) The echo side of the raw iceoryx2 round trip.
    #[command(hide = true)]
    BenchEcho(BenchEchoArgs),
}

#[derive(Args, Debug)]
struct ReportArgs {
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

#[derive(Args, Debug)]
struct RunArgs {
    #[command(flatten)]
    run: RunOptions,
    /// As fast as possible: no sleeping, no real-time priority, strict
    /// lockstep (results equal `sim`'s bit for bit).
    #[arg(long)]
    afap: bool,
    /// RK4 steps of the plant per cycle [default: 1].
    #[arg(long, value_name = "N")]
    plant_substeps: Option<u32>,
    /// What a late, missing, non-finite or out-of-limit wrench gets [default: hold].
    #[arg(long, value_enum)]
    policy: Option<Policy>,
    /// Stop after N consecutive misses [default: never].
    #[arg(long, value_name = "N")]
    stop_after: Option<u64>,
    /// Restart a controller process that exits, and resume control.
    #[arg(long)]
    respawn: bool,
    /// SCHED_FIFO priority of the cycle threads, 0 for none [default: 80].
    #[arg(long)]
    priority: Option<u8>,
    /// CPU for the cycle threads [default: the last one].
    #[arg(long)]
    cpu: Option<usize>,
    /// Print exactly one JSON object on stdout, whatever the outcome.
    #[arg(long)]
    json: bool,
    /// Write the per-cycle CSV trace (the format of `sim --trace`).
    #[arg(long, value_name = "FILE.csv")]
    trace: Option<PathBuf>,
    /// The MCAP log [default: runs/run-<time>-<pid>.mcap].
    #[arg(long, value_name = "FILE.mcap")]
    log: Option<PathBuf>,
    /// Testing: make the first controller process misbehave at one cycle:
    /// nan@K, out-of-limit@K, sleep:MS@K, exit@K or kill@K.
    #[arg(long, value_name = "KIND@CYCLE")]
    fault: Option<Fault>,
    /// The controller is a flight board on this link: serial:PATH[@BAUD]
    /// (for `octohil board --link pty`, the path it printed).
    #[arg(long, value_name = "LINK")]
    controller_link: Option<io::spec::LinkSpec>,
    /// The plant is a flight board on this link (the board stands for the
    /// vehicle): serial:PATH[@BAUD], slcan:..., can:...
    #[arg(long, value_name = "LINK")]
    plant_link: Option<io::spec::LinkSpec>,
    /// Number width on the board link [default: f64, or the configuration's].
    #[arg(long, value_enum)]
    link_precision: Option<LinkPrecision>,
    /// Hold the board link to the byte rate of its nominal baud (for a
    /// pseudo-terminal, which is otherwise far faster than the line it
    /// stands for).
    #[arg(long)]
    link_pace: bool,
    /// Run even where the link budget says the rate does not fit (the
    /// misses will tell).
    #[arg(long)]
    ignore_link_budget: bool,
    /// Emulate a link on the shared-memory path: the wrench applied at each
    /// cycle is the one computed MS milliseconds earlier.
    #[arg(long, value_name = "MS")]
    link_delay: Option<f64>,
    /// Emulated link: up to MS more delay, drawn per cycle (seeded).
    #[arg(long, value_name = "MS")]
    link_jitter: Option<f64>,
    /// Emulated link: lose each answer with probability P (seeded).
    #[arg(long, value_name = "P")]
    link_loss: Option<f64>,
}

/// Number width on a flight-board link.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum LinkPrecision {
    /// IEEE 754 binary64: bit-exact.
    F64,
    /// IEEE 754 binary32: half the bytes (tolerance in io/PROTOCOL.md).
    F32,
}

impl LinkPrecision {
    fn link(self) -> io::link::Precision {
        match self {
            Self::F64 => io::link::Precision::F64,
            Self::F32 => io::link::Precision::F32,
        }
    }
}

/// The board's role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum BoardRole {
    /// The board runs the control law.
    Controller,
    /// The board stands for the vehicle.
    Plant,
}

#[derive(Args, Debug)]
struct BoardArgs {
    #[command(flatten)]
    run: RunOptions,
    /// The side of the loop the board plays.
    #[arg(long, value_enum)]
    role: BoardRole,
    /// serial:PATH[@BAUD] or pty (a new pseudo-terminal).
    #[arg(long, value_name = "LINK")]
    link: io::spec::LinkSpec,
    /// Also send the unsaturated wrench and the sliding variable (more bytes).
    #[arg(long)]
    extended: bool,
    /// Hold writes to the byte rate of the link's nominal baud.
    #[arg(long)]
    link_pace: bool,
}

#[derive(Args, Debug)]
struct RoleArgs {
    /// The run's id (its iceoryx2 namespace).
    #[arg(long)]
    run_id: String,
    /// The executive's pid.
    #[arg(long)]
    parent_pid: u32,
    /// SCHED_FIFO priority of the role's cycle thread.
    #[arg(long)]
    priority: Option<u8>,
    /// CPU for the role's cycle thread.
    #[arg(long)]
    cpu: Option<usize>,
    /// Lock memory.
    #[arg(long)]
    lock_memory: bool,
    /// A fault to inject (controller).
    #[arg(long)]
    fault: Option<Fault>,
    /// Wait by yielding the CPU (the executive's --afap mode).
    #[arg(long)]
    yield_wait: bool,
    /// Which process of its role this is, from 1.
    #[arg(long, default_value_t = 1)]
    generation: u32,
    /// The controller is a flight board on this link (bridge mode).
    #[arg(long)]
    link: Option<io::spec::LinkSpec>,
    /// Number width on the link.
    #[arg(long, value_enum, default_value = "f64")]
    link_precision: LinkPrecision,
    /// Hold the link to its nominal baud.
    #[arg(long)]
    link_pace: bool,
    /// Emulated link: delay [cycles].
    #[arg(long)]
    emulate_delay: Option<u64>,
    /// Emulated link: largest jitter [cycles].
    #[arg(long, default_value_t = 0)]
    emulate_jitter: u64,
    /// Emulated link: loss probability.
    #[arg(long, default_value_t = 0.0)]
    emulate_loss: f64,
    /// Emulated link: seed.
    #[arg(long, default_value_t = 0)]
    emulate_seed: u64,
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
    /// How the plant and the controller carry the pose [default: twistor].
    #[arg(long, value_enum)]
    formulation: Option<FormulationName>,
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
    /// Write every cycle to an MCAP log (open it in Foxglove, or `octohil report`).
    #[arg(long, value_name = "FILE.mcap")]
    log: Option<PathBuf>,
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
        if let Some(f) = self.formulation {
            config.scenario.formulation = f;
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

/// Creates the `--trace` file, if one was asked for.
fn open_trace(path: Option<&std::path::Path>) -> Result<Option<TraceWriter>, UsageError> {
    path.map(|p| {
        TraceWriter::create(p)
            .with_context(|| format!("cannot create trace file {}", p.display()))
            .map_err(UsageError)
    })
    .transpose()
}

/// Flushes the trace and reports the first write error, if any.
fn finish_trace(
    trace: Option<TraceWriter>,
    path: Option<&std::path::Path>,
) -> Result<(), UsageError> {
    if let (Some(t), Some(p)) = (trace, path) {
        t.finish()
            .with_context(|| format!("cannot write trace file {}", p.display()))
            .map_err(UsageError)?;
    }
    Ok(())
}

fn sim_command(args: &SimArgs) -> Result<ExitCode, UsageError> {
    let scenario = args.run.scenario().map_err(UsageError)?;
    let mut trace = open_trace(args.trace.as_deref())?;
    let (config, _) = args.run.config().map_err(UsageError)?;
    let log = match &args.log {
        Some(p) => {
            Some(logging::open(p, &scenario, &config, "sim").map_err(|e| UsageError(e.into()))?)
        }
        None => None,
    };
    let time = logging::TimeBase {
        start_unix_ns: executive::rt::host::unix_now_ns(),
        period_ns: (1e9 / scenario.rate_hz).round() as u64,
    };
    let start = Instant::now();
    let (no_timing, no_status) = (logs::CycleTiming::default(), logs::CycleStatus::default());
    let result = sim::run(&scenario, |c| {
        if let Some(t) = trace.as_mut() {
            t.write(c);
        }
        if let Some(l) = &log {
            // Nothing runs against a clock here: wait for room, lose nothing.
            let scheduled = time.release(c.k);
            l.push_waiting(&logging::cycle_log(
                c, &time, scheduled, &no_timing, &no_status,
            ));
        }
    });
    let wall = start.elapsed().as_secs_f64();
    finish_trace(trace, args.trace.as_deref())?;
    let mut report = SimReport::new(&scenario, &result, wall);
    report.peak_rss_kib = executive::rt::host::peak_rss_kib();
    if let (Some(l), Some(p)) = (log, &args.log) {
        report.log = Some(p.display().to_string());
        let summary = report.to_json().ok();
        l.finish(logging::attachments(summary, None))
            .map_err(|e| UsageError(e.into()))?;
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

/// The `run --json` object: the `sim` keys and the executive's.
#[derive(serde::Serialize)]
struct RunReport {
    #[serde(flatten)]
    sim: SimReport,
    #[serde(flatten)]
    extras: run::summary::RunExtras,
    /// Cycle records the logger dropped (real time only; zero is the target).
    logger_dropped: u64,
}

fn run_command(args: &RunArgs) -> Result<ExitCode, UsageError> {
    let (mut config, source) = args.run.config().map_err(UsageError)?;
    if let Some(n) = args.plant_substeps {
        config.scenario.plant_substeps = n;
    }
    let e = &mut config.executive;
    if let Some(link) = &args.controller_link {
        e.controller_link = Some(link.to_string());
    }
    if let Some(p) = args.link_precision {
        e.link_precision = p.link().as_str().to_string();
    }
    e.link_pace |= args.link_pace;
    if let Some(p) = args.policy {
        e.policy = p;
    }
    if let Some(n) = args.stop_after {
        e.stop_after = n;
    }
    e.respawn |= args.respawn;
    if let Some(p) = args.priority {
        e.priority = p;
    }
    if args.cpu.is_some() {
        e.cpu = args.cpu;
    }
    let scenario = config
        .scenario(&format!("{source} (with command-line flags)"))
        .map_err(|e| UsageError(e.into()))?;
    let mut trace = open_trace(args.trace.as_deref())?;
    let link_precision = if config.executive.link_precision == "f32" {
        LinkPrecision::F32
    } else {
        LinkPrecision::F64
    };
    // Checked with the rest of the configuration above.
    let controller_link = config
        .executive
        .controller_link
        .as_deref()
        .map(str::parse::<io::spec::LinkSpec>)
        .transpose()
        .map_err(|e| UsageError(anyhow::anyhow!(e)))?;
    let emulation = link_emulation(args, &scenario)?;
    if emulation.is_some() && (controller_link.is_some() || args.plant_link.is_some()) {
        return Err(UsageError(anyhow::anyhow!(
            "--link-delay, --link-jitter and --link-loss emulate a link on the shared-memory path; they do not go with --controller-link or --plant-link"
        )));
    }
    let mode = run::RunMode {
        afap: args.afap,
        fault: args.fault,
        controller_link: controller_link.clone(),
        plant_link: args.plant_link.clone(),
        link_precision: link_precision.link(),
        link_pace: config.executive.link_pace,
        emulation,
    };
    for (link, role) in [
        (controller_link.as_ref(), io::link::Role::Controller),
        (args.plant_link.as_ref(), io::link::Role::Plant),
    ] {
        let Some(link) = link else { continue };
        run::budget::check(
            link,
            role,
            link_precision.link(),
            config.executive.link_pace,
            &scenario,
            config.executive.deadline_fraction,
            !(args.afap || args.ignore_link_budget),
        )
        .map_err(UsageError)?;
    }
    let log_path = args.log.clone().unwrap_or_else(logging::default_path);
    let mode_name = if args.afap { "afap" } else { "realtime" };
    let log = logging::open(&log_path, &scenario, &config, mode_name)
        .map_err(|e| UsageError(e.into()))?;
    eprintln!("octohil: logging to {}", log_path.display());
    let period_ns = (1e9 / scenario.rate_hz).round() as u64;
    // Trace rows leave the cycle thread through a preallocated queue; a
    // writer thread does the I/O. In real time a full queue drops the row
    // (counted); with --afap the loop waits for room, so nothing is lost.
    let queue = crossbeam::queue::ArrayQueue::new(16_384);
    let done = std::sync::atomic::AtomicBool::new(false);
    let (output, time) = std::thread::scope(|scope| {
        let writer = trace.as_mut().map(|t| {
            let (queue, done) = (&queue, &done);
            scope.spawn(move || loop {
                match queue.pop() {
                    Some(r) => t.write(&r),
                    None if done.load(std::sync::atomic::Ordering::Acquire) && queue.is_empty() => {
                        break
                    }
                    None => std::thread::sleep(std::time::Duration::from_millis(1)),
                }
            })
        });
        let mut observer = RunObserver {
            log: &log,
            trace: writer.is_some().then_some(&queue),
            afap: args.afap,
            time: logging::TimeBase {
                start_unix_ns: 0,
                period_ns,
            },
        };
        let result = run::run(&config, &scenario, &mode, &mut observer);
        done.store(true, std::sync::atomic::Ordering::Release);
        if let Some(w) = writer {
            let _ = w.join();
        }
        (result, observer.time)
    });
    let output = output.map_err(UsageError)?;
    finish_trace(trace, args.trace.as_deref())?;
    let mut sim = SimReport::new(&scenario, &output.result, output.wall_time_s);
    sim.log = Some(log_path.display().to_string());
    sim.peak_rss_kib = executive::rt::host::peak_rss_kib();
    let partial = RunReport {
        sim: sim.clone(),
        extras: output.extras.clone(),
        logger_dropped: 0,
    };
    let summary = serde_json::to_string(&partial).ok();
    let log_stats = log
        .finish(logging::attachments(
            summary,
            Some((&output.extras.timings, &time, output.wall_time_s)),
        ))
        .map_err(|e| UsageError(e.into()))?;
    if log_stats.dropped > 0 {
        eprintln!(
            "octohil: the logger dropped {} cycle records",
            log_stats.dropped
        );
    }
    let report = RunReport {
        sim,
        extras: output.extras,
        logger_dropped: log_stats.dropped,
    };
    if args.json {
        let json = serde_json::to_string(&report)
            .context("cannot encode the report")
            .map_err(UsageError)?;
        println!("{json}");
    } else {
        print!("{}", report.sim.to_table());
        print!("{}", run_table(&report.extras));
    }
    Ok(match output.stop {
        Some(s) => {
            eprintln!("octohil: the run stopped: {}", s.as_str());
            ExitCode::from(s.exit_code())
        }
        None => ExitCode::SUCCESS,
    })
}

/// What `octohil run` does with each cycle: the log, and the trace queue.
struct RunObserver<'a> {
    log: &'a logs::LogSink,
    trace: Option<&'a crossbeam::queue::ArrayQueue<CycleRecord>>,
    afap: bool,
    time: logging::TimeBase,
}

impl run::cycle_loop::Observer for RunObserver<'_> {
    fn started(&mut self, start_unix_ns: u64, realtime: &executive::rt::RealtimeJson) {
        self.time.start_unix_ns = start_unix_ns;
        self.log
            .add_metadata("realtime", logging::realtime_metadata(realtime));
    }

    fn cycle(
        &mut self,
        record: &CycleRecord,
        timing: &logs::CycleTiming,
        status: &logs::CycleStatus,
    ) -> bool {
        let entry = logging::cycle_log(
            record,
            &self.time,
            executive::rt::host::unix_now_ns(),
            timing,
            status,
        );
        if self.afap {
            self.log.push_waiting(&entry);
        } else {
            self.log.push(&entry);
        }
        let Some(queue) = self.trace else {
            return true;
        };
        let mut r = *record;
        loop {
            match queue.push(r) {
                Ok(()) => return true,
                Err(back) if self.afap => {
                    r = back;
                    std::thread::yield_now();
                }
                Err(_) => return false,
            }
        }
    }

    fn event(&mut self, e: &executive::cycle::events::Event, start_unix_ns: u64) {
        self.log.push_event(&logs::EventLog {
            cycle: e.cycle,
            log_time_ns: start_unix_ns + e.cycle * self.time.period_ns,
            level: e.kind.level(),
            kind: e.kind.as_str(),
            detail: e.detail,
        });
    }
}

fn run_table(x: &run::summary::RunExtras) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "mode {} | policy {} | {} {:?} on CPU {:?} | mlockall {} | dma latency held {}",
        x.mode,
        x.policy,
        x.realtime.sched_policy,
        x.realtime.priority,
        x.realtime.affinity,
        x.realtime.mlockall,
        x.realtime.dma_latency_held
    );
    let _ = writeln!(
        o,
        "{:<22}{:>10}{:>10}{:>10}{:>10}{:>10}{:>9}",
        "timing [us]", "p50", "p90", "p99", "p99.9", "max", "count"
    );
    let t = &x.timing;
    for (name, s) in [
        ("wakeup", &t.wakeup),
        ("release_lag", &t.release_lag),
        ("state_to_controller", &t.state_to_controller),
        ("controller_compute", &t.controller_compute),
        ("wrench_to_apply", &t.wrench_to_apply),
        ("cycle", &t.cycle),
        ("round_trip", &t.round_trip),
        ("link_round_trip", &t.link_round_trip),
        ("plant_link_round_trip", &t.plant_link_round_trip),
    ] {
        if (name == "link_round_trip" && x.link.is_none())
            || (name == "plant_link_round_trip" && x.plant_link.is_none())
        {
            continue;
        }
        let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
        let _ = writeln!(
            o,
            "{name:<22}{:>10}{:>10}{:>10}{:>10}{:>10}{:>9}",
            f(s.p50_us),
            f(s.p90_us),
            f(s.p99_us),
            f(s.p999_us),
            f(s.max_us),
            s.count
        );
    }
    let m = &x.misses;
    let _ = writeln!(
        o,
        "allocations after warm-up: executive {} plant {} controller {}",
        x.allocations.executive, x.allocations.plant, x.allocations.controller
    );
    let _ = writeln!(o, "misses: host_late {} late_wakeups {} catch_up {} controller_late {} non_finite {} out_of_limit {} stale {} out_of_order {} fallback_applied {}",
        m.host_late, m.late_wakeups, m.catch_up, m.controller_late, m.non_finite, m.out_of_limit, m.stale, m.out_of_order, m.fallback_applied);
    for (side, l) in [("controller", &x.link), ("plant", &x.plant_link)] {
        let Some(l) = l else { continue };
        let counts: Vec<String> = l.counts.iter().map(|(k, v)| format!("{k} {v}")).collect();
        let _ = writeln!(
            o,
            "{side} link {} ({}): {}",
            l.spec,
            l.precision,
            counts.join(" ")
        );
    }
    for e in &x.events {
        let _ = writeln!(o, "event at cycle {}: {} ({})", e.cycle, e.kind, e.detail);
    }
    o
}

/// The emulated link of `--link-delay/--link-jitter/--link-loss`, in
/// cycles of the scenario's rate.
fn link_emulation(
    args: &RunArgs,
    scenario: &executive::config::Scenario,
) -> Result<Option<executive::cycle::emulation::LinkEmulation>, UsageError> {
    if args.link_delay.is_none() && args.link_jitter.is_none() && args.link_loss.is_none() {
        return Ok(None);
    }
    let cycles = |name: &str, ms: Option<f64>| -> Result<u64, UsageError> {
        let ms = ms.unwrap_or(0.0);
        if !(0.0..=60_000.0).contains(&ms) {
            return Err(UsageError(anyhow::anyhow!(
                "--{name} must be 0 to 60000 ms, got {ms}"
            )));
        }
        Ok((ms * scenario.rate_hz / 1000.0).round() as u64)
    };
    let loss = args.link_loss.unwrap_or(0.0);
    if !(0.0..=1.0).contains(&loss) {
        return Err(UsageError(anyhow::anyhow!(
            "--link-loss must be a probability from 0 to 1, got {loss}"
        )));
    }
    Ok(Some(executive::cycle::emulation::LinkEmulation {
        delay: cycles("link-delay", args.link_delay)?,
        jitter: cycles("link-jitter", args.link_jitter)?,
        loss,
        seed: scenario.seed ^ 0x6c69_6e6b,
    }))
}

fn board_command(args: &BoardArgs) -> Result<ExitCode, UsageError> {
    let scenario = args.run.scenario().map_err(UsageError)?;
    let options = executive::board::BoardOptions {
        role: match args.role {
            BoardRole::Controller => io::link::Role::Controller,
            BoardRole::Plant => io::link::Role::Plant,
        },
        link: args.link.clone(),
        extended: args.extended,
        pace: args.link_pace,
    };
    match executive::board::board_main(&options, &scenario) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) => {
            eprintln!("octohil board: {e:#}");
            Ok(ExitCode::from(1))
        }
    }
}

fn role_command(args: &RoleArgs, controller: bool) -> Result<ExitCode, UsageError> {
    let options = run::role::options::RoleOptions {
        run_id: args.run_id.clone(),
        parent_pid: args.parent_pid,
        realtime: executive::rt::RealtimeRequest {
            priority: args.priority,
            cpu: args.cpu,
            lock_memory: args.lock_memory,
        },
        fault: args.fault,
        yield_wait: args.yield_wait,
        generation: args.generation,
        link: args.link.clone(),
        link_precision: args.link_precision.link(),
        link_pace: args.link_pace,
        emulation: args
            .emulate_delay
            .map(|delay| executive::cycle::emulation::LinkEmulation {
                delay,
                jitter: args.emulate_jitter,
                loss: args.emulate_loss,
                seed: args.emulate_seed,
            }),
    };
    let result = if controller {
        run::role::controller_main(&options)
    } else {
        run::role::plant_main(&options)
    };
    match result {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) => {
            eprintln!(
                "octohil {}: {e:#}",
                if controller { "controller" } else { "plant" }
            );
            Ok(ExitCode::from(1))
        }
    }
}

/// What a log says of its run, in the shape of `sim --json` (and, for logs
/// of `octohil run`, with `run --json`'s `timing` and `misses`).
#[derive(serde::Serialize)]
struct LogReport {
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

fn report_command(args: &ReportArgs) -> Result<ExitCode, UsageError> {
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
        Command::Run(a) => run_command(a),
        Command::Plant(a) => role_command(a, false),
        Command::Controller(a) => role_command(a, true),
        Command::Board(a) => board_command(a),
        Command::Sweep(a) => batch_command(a, true),
        Command::Compare(a) => batch_command(a, false),
        Command::Report(a) => report_command(a),
        Command::Config(a) => config_command(a),
        Command::Bench(a) => bench_command(a),
        Command::BenchEcho(a) => bench_echo_command(a),
    };
    match result {
        Ok(code) => code,
        Err(UsageError(e)) => {
            eprintln!("octohil: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

#[derive(Args, Debug)]
struct BenchArgs {
    /// Print exactly one JSON object on stdout: the raw figures and `ratios`.
    #[arg(long, conflicts_with = "markdown")]
    json: bool,
    /// Print a markdown section for BENCHMARKS.md, between its markers.
    #[arg(long)]
    markdown: bool,
    /// Duration of each real-time measurement at 1 kHz [s]; the 10 kHz ones
    /// and the logger's run for half of it.
    #[arg(long, value_name = "S", default_value_t = executive::bench::DEFAULT_SECONDS, allow_negative_numbers = true)]
    seconds: f64,
    /// Also replace the section between the markers in FILE (appended if it
    /// has none), leaving the rest of the file as it is.
    #[arg(long, value_name = "FILE")]
    write: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct BenchEchoArgs {
    /// The iceoryx2 namespace of the bench.
    #[arg(long)]
    run_id: String,
    /// CPU to run on.
    #[arg(long)]
    cpu: usize,
}

/// `octohil bench`: all in [`executive::bench`].
fn bench_command(a: &BenchArgs) -> Result<ExitCode, UsageError> {
    use executive::bench;
    let fail = |e: bench::BenchError| UsageError(e.into());
    let exe = std::env::current_exe().map_err(|e| fail(bench::BenchError::Exe(e)))?;
    let options = bench::BenchOptions::new(exe, a.seconds, bench::command_line()).map_err(fail)?;
    let format = match (a.json, a.markdown) {
        (true, _) => bench::Format::Json,
        (_, true) => bench::Format::Markdown,
        _ => bench::Format::Table,
    };
    bench::bench_main(&options, format, a.write.as_deref()).map_err(fail)?;
    Ok(ExitCode::SUCCESS)
}

/// The echo side of `bench`'s raw round trip.
fn bench_echo_command(a: &BenchEchoArgs) -> Result<ExitCode, UsageError> {
    match executive::bench::round_trip::echo_main(&a.run_id, a.cpu) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) => {
            eprintln!("octohil bench-echo: {e}");
            Ok(ExitCode::from(1))
        }
    }
}
