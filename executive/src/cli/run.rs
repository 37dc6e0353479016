//! `octohil run`: the real-time executive, its log, its trace and its
//! report.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Args;

use executive::config::{Config, LinkPrecision, NoisePreset, Overrides, Policy, Scenario};
use executive::report::RunReport;
use executive::run::role::options::Fault;
use executive::{logging, observe, run};

use super::{finish_trace, open_trace, scheduled, FaultFlag, RunOptions, UsageError};

#[derive(Args, Debug)]
pub(crate) struct RunArgs {
    #[command(flatten)]
    run: RunOptions,
    /// As fast as possible: no sleeping, no real-time priority, strict
    /// lockstep (results equal `sim`'s bit for bit).
    #[arg(long)]
    afap: bool,
    /// RK4 steps of the plant per cycle.
    #[arg(long, value_name = "N")]
    plant_substeps: Option<u32>,
    /// What a late, missing, non-finite or out-of-limit wrench gets.
    #[arg(long, value_enum)]
    policy: Option<Policy>,
    /// Stop after N consecutive misses; 0 never stops.
    #[arg(long, value_name = "N")]
    stop_after: Option<u64>,
    /// Restart a controller process that exits, and resume control.
    #[arg(long)]
    respawn: bool,
    /// SCHED_FIFO priority of the cycle threads, 0 for none.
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
    /// A scheduled fault, after the configuration's [[faults]] (repeatable):
    /// rotor:R:EFFICIENCY@AT[-UNTIL], wind:VX,VY,VZ[:SEVERITY]@AT[-UNTIL],
    /// sensor:NAME:MODE[:VALUE]@AT[-UNTIL] or link:controller@AT[-UNTIL]
    /// (README "Faults and wind"). Testing: nan@K, out-of-limit@K,
    /// sleep:MS@K, exit@K or kill@K make the first controller process
    /// misbehave at cycle K (one of those at most).
    #[arg(long, value_name = "SPEC")]
    fault: Vec<FaultFlag>,
    /// The controller is a flight board on this link: serial:PATH[@BAUD]
    /// (for `octohil board --link pty`, the path it printed), slcan:...,
    /// can:..., a PX4 board (mavlink+tcp:HOST:PORT, mavlink+serial:PATH,
    /// mavlink+udp:HOST:PORT) or ArduPilot SITL
    /// (ardupilot+udp:[HOST:]PORT).
    #[arg(long, value_name = "LINK")]
    controller_link: Option<io::spec::LinkSpec>,
    /// The plant is a flight board on this link (the board stands for the
    /// vehicle): serial:PATH[@BAUD], slcan:..., can:...
    #[arg(long, value_name = "LINK")]
    plant_link: Option<io::spec::LinkSpec>,
    /// Number width on the board link.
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
    /// Spin on the clock for the last US microseconds before each release
    /// instead of sleeping (0): on time to the clock, for that much CPU a
    /// cycle.
    #[arg(long, value_name = "US")]
    spin_us: Option<u64>,
    /// Polled hops: each role polls for its input from US microseconds
    /// before each release until US after it, then blocks (0: block on
    /// events only); for CPU time on both CPUs.
    #[arg(long, value_name = "US")]
    poll_us: Option<u64>,
    /// Serve the run live over the Foxglove WebSocket protocol on ADDR:PORT
    /// [default: 127.0.0.1:8765]: the log's topics and schemas, so the
    /// layout in logs/foxglove/ works live. Beyond loopback it warns: the
    /// stream has no authentication.
    #[arg(long, value_name = "ADDR:PORT", num_args = 0..=1, default_missing_value = "127.0.0.1:8765")]
    live: Option<std::net::SocketAddr>,
    /// With the live view: at most HZ messages a second on each per-cycle
    /// topic (the log keeps every cycle) [default: every cycle, or the
    /// config's logs.live_hz].
    #[arg(long, value_name = "HZ")]
    live_hz: Option<f64>,
    /// No status line on the terminal while the run goes (there is none
    /// anyway when stderr is not a terminal).
    #[arg(long)]
    quiet: bool,
}

/// The `run --json` object: the `sim` keys and the executive's.
#[derive(serde::Serialize)]
pub(crate) struct RunJson {
    #[serde(flatten)]
    sim: RunReport,
    #[serde(flatten)]
    extras: run::summary::RunExtras,
    /// Cycle records the logger dropped (real time only; zero is the target).
    logger_dropped: u64,
    /// From cycle 0's release to the log's last byte written [s]: the loop
    /// and whatever the log writer still had to do after it (`null` before
    /// the log is finished, in the summary the log itself holds).
    log_complete_s: Option<f64>,
    /// Simulated seconds over [`Self::log_complete_s`]: how fast a whole
    /// run goes, its record included (`realtime_factor` times the loop only).
    realtime_factor_with_log: Option<f64>,
    /// With `--live`: messages the live view's clients missed, summed over
    /// clients (what a client's full queue refused, and what was still
    /// queued for it when it left); absent without it.
    #[serde(skip_serializing_if = "Option::is_none")]
    live_dropped: Option<u64>,
}

pub(crate) fn run_command(args: &RunArgs) -> Result<ExitCode, UsageError> {
    let (config, scenario, mode) = resolve(args)?;
    let free_flight = scenario.kind == executive::config::ScenarioKind::Free;
    let mut trace = open_trace(args.trace.as_deref(), free_flight)?;
    let log_path = args.log.clone().unwrap_or_else(logging::default_path);
    // The live view before anything takes real-time priority: its threads
    // inherit this one's.
    let (live, tap) = match config.live_address() {
        Some(address) => {
            let thinning = executive::live::Thinning::at_hz(config.logs.live_hz);
            let (live, tap) =
                executive::live::Live::start(address, thinning).map_err(UsageError)?;
            eprintln!("octohil: live view on ws://{}", live.address);
            (Some(live), Some(tap))
        }
        None => (None, None),
    };
    let log = logging::open(
        &log_path,
        &scenario,
        &config,
        if args.afap { "afap" } else { "realtime" },
        tap,
    )
    .map_err(|e| UsageError(e.into()))?;
    eprintln!("octohil: logging to {}", log_path.display());
    let period_ns = scenario.period_ns();
    // Started here, before the run takes real-time priority: the status
    // line's thread stays unpinned at normal priority.
    let progress = std::sync::Arc::new(executive::progress::Progress::default());
    let shape = executive::progress::RunShape {
        planned: scenario.cycles,
        rate_hz: scenario.rate_hz,
        link: config
            .executive
            .controller_link
            .as_ref()
            .or(config.executive.plant_link.as_ref())
            .map(ToString::to_string),
    };
    let status = executive::progress::StatusLine::start(
        std::sync::Arc::clone(&progress),
        executive::progress::run_render(shape, Some(log_path.clone())),
        args.quiet,
    );
    let (output, time) = observe::observed(
        &log,
        trace.as_mut(),
        (args.afap, Some(&progress)),
        (period_ns, executive::logging::LogDetail::of(&config)),
        |observer| run::run(&config, &scenario, &mode, observer),
    );
    if let Some(s) = status {
        s.finish();
    }
    let output = output.map_err(UsageError)?;
    finish_trace(trace, args.trace.as_deref())?;
    let sim = RunReport::of_run(&scenario, &output.result, output.wall_time_s)
        .with_log_and_memory(Some(&log_path), executive::rt::host::peak_rss_kib());
    let mut report = RunJson {
        sim,
        extras: output.extras,
        logger_dropped: 0,
        log_complete_s: None,
        realtime_factor_with_log: None,
        live_dropped: None,
    };
    // The log's summary is written before the logger's own count is known.
    let summary = serde_json::to_string(&report).ok();
    let log_stats = log
        .finish(logging::attachments(
            summary,
            Some((&report.extras.timings, &time, output.wall_time_s)),
        ))
        .map_err(|e| UsageError(e.into()))?;
    if log_stats.dropped > 0 {
        eprintln!(
            "octohil: the logger dropped {} cycle records",
            log_stats.dropped
        );
    }
    report.logger_dropped = log_stats.dropped;
    report.live_dropped = live.map(executive::live::Live::stop);
    let complete_ns = executive::rt::host::unix_now_ns().saturating_sub(time.start_unix_ns);
    let complete_s = complete_ns as f64 / 1e9;
    report.log_complete_s = Some(complete_s);
    report.realtime_factor_with_log =
        (complete_s > 0.0).then(|| output.result.cycles_run as f64 / scenario.rate_hz / complete_s);
    print_report(&report, args.json)?;
    Ok(match output.stop {
        Some(s) => {
            if let Some(e) = &report.extras.error {
                eprintln!("octohil: the run could not start: {e}");
            }
            eprintln!("octohil: the run stopped: {}", s.as_str());
            ExitCode::from(s.exit_code())
        }
        None => ExitCode::SUCCESS,
    })
}

/// The command line's values over the file's (see `config::Overrides`).
fn overrides(args: &RunArgs) -> Overrides {
    Overrides {
        plant_substeps: args.plant_substeps,
        policy: args.policy,
        stop_after: args.stop_after,
        respawn: args.respawn,
        priority: args.priority,
        cpu: args.cpu,
        controller_link: args.controller_link.clone(),
        plant_link: args.plant_link.clone(),
        link_precision: args.link_precision,
        link_pace: args.link_pace,
        spin_us: args.spin_us,
        poll_us: args.poll_us,
        live: args.live,
        live_hz: args.live_hz,
        faults: scheduled(&args.fault),
        ..args.run.overrides()
    }
}

/// The one testing switch of the controller process among `--fault`s.
fn process_fault(args: &RunArgs) -> Result<Option<Fault>, UsageError> {
    let mut process = args.fault.iter().filter_map(|f| match f {
        FaultFlag::Process(p) => Some(*p),
        FaultFlag::Scheduled(_) => None,
    });
    let first = process.next();
    if process.next().is_some() {
        return Err(UsageError(anyhow::anyhow!(
            "at most one --fault of the controller process (nan@K, out-of-limit@K, sleep:MS@K, exit@K, kill@K)"
        )));
    }
    Ok(first)
}

/// The configuration with the flags applied, the scenario it gives, and
/// how to run it; refuses what cannot run (a bad value, a link that cannot
/// carry the rate, emulation with a real link).
fn resolve(args: &RunArgs) -> Result<(Config, Scenario, run::RunMode), UsageError> {
    let (mut config, source) = args.run.load().map_err(UsageError)?;
    overrides(args).apply(&mut config);
    let motor_board = config.executive.motor_board();
    if motor_board && config.scenario.noise != NoisePreset::Off {
        // A PX4 board reads synthesized sensors with noise of their own
        // ([mavlink] *_noise); the pose noise of the paper's scenario would
        // only corrupt the state they are made from.
        config.scenario.noise = NoisePreset::Off;
    }
    let scenario = config
        .scenario(&format!("{source} (with command-line flags)"))
        .map_err(|e| UsageError(e.into()))?;
    if scenario.kind == executive::config::ScenarioKind::Free && !motor_board {
        return Err(UsageError(anyhow::anyhow!(
            "[scenario] kind = \"free\" has no desired pose to track: it needs a board that flies itself (--controller-link mavlink+... or ardupilot+udp:...)"
        )));
    }
    let e = &config.executive;
    let (controller_link, plant_link) = (e.controller_link.clone(), e.plant_link.clone());
    let emulation = link_emulation(args, &scenario)?;
    if emulation.is_some() && (controller_link.is_some() || plant_link.is_some()) {
        return Err(UsageError(anyhow::anyhow!(
            "--link-delay, --link-jitter and --link-loss emulate a link on the shared-memory path; they do not go with --controller-link or --plant-link"
        )));
    }
    let cpus = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    if e.poll_us > 0 && !args.afap && cpus < 2 {
        return Err(UsageError(anyhow::anyhow!(
            "polled hops (poll_us = {}) need two CPUs, the executive on one and the roles on the other, and this host offers {cpus}: drop --poll-us or set [executive] poll_us = 0",
            e.poll_us
        )));
    }
    let precision = io::link::Precision::from(e.link_precision);
    for (link, role) in [
        (controller_link.as_ref(), io::link::Role::Controller),
        (plant_link.as_ref(), io::link::Role::Plant),
    ] {
        let Some(link) = link else { continue };
        let enforce = !(args.afap || args.ignore_link_budget);
        run::budget::check(
            link,
            role,
            precision,
            e.link_pace,
            &scenario,
            e.deadline_fraction,
            enforce,
        )
        .map_err(UsageError)?;
    }
    let mode = run::RunMode {
        afap: args.afap,
        fault: process_fault(args)?,
        controller_link,
        plant_link,
        link_precision: precision,
        link_pace: e.link_pace,
        emulation,
    };
    Ok((config, scenario, mode))
}

/// The one JSON object, or the tables.
fn print_report(report: &RunJson, json: bool) -> Result<(), UsageError> {
    if json {
        let json = serde_json::to_string(report)
            .context("cannot encode the report")
            .map_err(UsageError)?;
        println!("{json}");
    } else {
        print!("{}", report.sim.to_table());
        print!("{}", report.extras.to_table());
    }
    Ok(())
}

/// The emulated link of `--link-delay/--link-jitter/--link-loss`, in
/// cycles of the scenario's rate.
fn link_emulation(
    args: &RunArgs,
    scenario: &Scenario,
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
