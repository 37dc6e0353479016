//! `octohil board`: the flight-board emulator.

use std::process::ExitCode;

use clap::Args;

use super::{RunOptions, UsageError};
use executive::board::BoardFault;
use executive::config::{FaultEntry, FaultWhat, SensorName};

/// One `--fault` of the board: a scheduled fault for the plant the board
/// stands for (`rotor:3:0@2`), or a way to be broken on purpose (`crc`).
#[derive(Clone, Debug)]
pub(crate) enum BoardFaultFlag {
    /// A `[[faults]]` entry, after the configuration's.
    Scheduled(FaultEntry),
    /// A broken board, for `octohil conform` and the run's tests.
    Broken(BoardFault),
}

impl std::str::FromStr for BoardFaultFlag {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        use executive::config::fault_spec::{is_fault_spec, parse_fault_spec};
        if is_fault_spec(s) {
            return parse_fault_spec(s).map(Self::Scheduled);
        }
        <BoardFault as clap::ValueEnum>::from_str(s, true)
            .map(Self::Broken)
            .map_err(|_| {
                let broken: Vec<String> = <BoardFault as clap::ValueEnum>::value_variants()
                    .iter()
                    .filter_map(clap::ValueEnum::to_possible_value)
                    .map(|v| v.get_name().to_string())
                    .collect();
                format!(
                    "`{s}` is neither a scheduled fault (rotor:R:EFFICIENCY@AT[-UNTIL], wind:VX,VY,VZ[:SEVERITY]@AT[-UNTIL], sensor:pose:MODE[:VALUE]@AT[-UNTIL]) nor a broken board ({})",
                    broken.join(", ")
                )
            })
    }
}

/// The flags' scheduled faults, refused where the board has no plant to
/// apply them to, and the one broken-board switch.
fn board_faults(
    role: BoardRole,
    flags: &[BoardFaultFlag],
) -> Result<(Vec<FaultEntry>, Option<BoardFault>), UsageError> {
    let mut scheduled = Vec::new();
    let mut broken = None;
    for flag in flags {
        match flag {
            BoardFaultFlag::Broken(b) if broken.replace(*b).is_some() => {
                return Err(UsageError(anyhow::anyhow!(
                    "at most one broken-board --fault (crc, cycle, hang, ...)"
                )));
            }
            BoardFaultFlag::Broken(_) => {}
            BoardFaultFlag::Scheduled(e) => {
                plant_board_applies(role, e)?;
                scheduled.push(e.clone());
            }
        }
    }
    Ok((scheduled, broken))
}

/// Whether a board in `role` has what `e` acts on: only a plant board
/// has a vehicle, and it is sent no sensors and owns no link.
fn plant_board_applies(role: BoardRole, e: &FaultEntry) -> Result<(), UsageError> {
    let refuse = |why: &str| Err(UsageError(anyhow::anyhow!("--fault: {why}")));
    if role != BoardRole::Plant {
        return refuse(
            "a scheduled fault acts on the plant, and this board does not fly one: give it to the host (`octohil run --fault ...`), whose plant the board is controlling",
        );
    }
    match e.what {
        FaultWhat::Rotor { .. } | FaultWhat::Wind { .. } => Ok(()),
        FaultWhat::Sensor {
            sensor: SensorName::Pose,
            ..
        } => Ok(()),
        FaultWhat::Sensor { .. } => refuse(
            "a plant board sends the measured pose and no sensors: only sensor:pose:... acts here",
        ),
        FaultWhat::Link { .. } => refuse(
            "the links are the host's to cut or slow: give link:... to `octohil run --fault`",
        ),
    }
}

/// The board's role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum BoardRole {
    /// The board runs the control law.
    Controller,
    /// The board stands for the vehicle.
    Plant,
    /// A PX4 stand-in on a MAVLink link (mavlink+tcp:, mavlink+serial:):
    /// arms, takes off, flies 3 m east, hovers, lands.
    Autopilot,
}

impl BoardRole {
    /// The protocol's role, for an octolink board.
    pub(crate) fn role(self) -> Option<io::link::Role> {
        match self {
            Self::Controller => Some(io::link::Role::Controller),
            Self::Plant => Some(io::link::Role::Plant),
            Self::Autopilot => None,
        }
    }
}

#[derive(Args, Debug)]
pub(crate) struct BoardArgs {
    #[command(flatten)]
    run: RunOptions,
    /// The side of the loop the board plays.
    #[arg(long, value_enum)]
    role: BoardRole,
    /// serial:PATH[@BAUD] or pty (a new pseudo-terminal); for the
    /// autopilot, mavlink+tcp:HOST:PORT (it connects) or
    /// mavlink+serial:PATH|pty.
    #[arg(long, value_name = "LINK")]
    link: io::spec::LinkSpec,
    /// The autopilot: how long to keep trying to reach the simulator [s].
    #[arg(long, default_value_t = 30.0)]
    connect_timeout: f64,
    /// The autopilot: run at this SCHED_FIFO priority (1-99) and pinned to
    /// --cpu, as a board would run on a processor of its own; without it,
    /// the normal scheduler.
    #[arg(long, value_name = "P")]
    priority: Option<u8>,
    /// The autopilot's CPU (with --priority) [default: the first].
    #[arg(long, value_name = "C")]
    cpu: Option<usize>,
    /// Testing, autopilot: say nothing until this sensor time, as PX4 does
    /// while it boots [s].
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    boot_silence: f64,
    /// Testing, autopilot: fall silent from this sensor time on [s].
    #[arg(long, value_name = "S")]
    silent_after: Option<f64>,
    /// Testing, autopilot: before every N-th answer, send noise and a
    /// damaged copy of it.
    #[arg(long, value_name = "N", default_value_t = 0)]
    garble_every: u32,
    /// Also send the unsaturated wrench and the sliding variable (more bytes).
    #[arg(long)]
    extended: bool,
    /// With --role plant, a scheduled fault of the vehicle the board
    /// stands for, after the configuration's [[faults]] (repeatable):
    /// rotor:R:EFFICIENCY@AT[-UNTIL], wind:VX,VY,VZ[:SEVERITY]@AT[-UNTIL] or
    /// sensor:pose:MODE[:VALUE]@AT[-UNTIL]. Testing, any role: a broken
    /// board (crc, cycle, precision, no-time-sync, ignore-silence, hang,
    /// bye, ack-precision, lose-once, withhold), to see `octohil conform`
    /// or a run catch it.
    #[arg(long, value_name = "SPEC")]
    fault: Vec<BoardFaultFlag>,
    /// Hold writes to the byte rate of the link's nominal baud.
    #[arg(long)]
    link_pace: bool,
    /// No status line on the terminal (there is none anyway when stderr is
    /// not a terminal).
    #[arg(long)]
    quiet: bool,
    /// Serve each run the board serves live over the Foxglove WebSocket
    /// protocol on ADDR:PORT [default: 127.0.0.1:8766, one above `run
    /// --live`'s, so a host and its board on one machine both can]: the
    /// board's side of the run on the log's topics. Beyond loopback it
    /// warns: the stream has no authentication.
    #[arg(long, value_name = "ADDR:PORT", num_args = 0..=1, default_missing_value = "127.0.0.1:8766")]
    live: Option<std::net::SocketAddr>,
    /// With --live: at most HZ messages a second on each per-cycle topic
    /// [default: every cycle].
    #[arg(long, value_name = "HZ", requires = "live")]
    live_hz: Option<f64>,
}

pub(crate) fn board_command(args: &BoardArgs) -> Result<ExitCode, UsageError> {
    let (scheduled, broken) = board_faults(args.role, &args.fault)?;
    let scenario = args.run.board_scenario(scheduled).map_err(UsageError)?;
    let Some(role) = args.role.role() else {
        return autopilot(args, &scenario);
    };
    if args.link.mavlink().is_some() {
        return Err(UsageError(anyhow::anyhow!(
            "a MAVLink link is for --role autopilot; the controller and plant roles speak octolink"
        )));
    }
    let options = executive::board::BoardOptions {
        role,
        link: args.link.clone(),
        extended: args.extended,
        pace: args.link_pace,
        fault: broken,
        quiet: args.quiet,
        live: args.live.map(|a| (a, args.live_hz)),
    };
    match executive::board::board_main(&options, &scenario) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) => {
            eprintln!("octohil board: {e:#}");
            Ok(ExitCode::from(1))
        }
    }
}

/// `--role autopilot`: the PX4 stand-in.
fn autopilot(
    args: &BoardArgs,
    scenario: &executive::config::Scenario,
) -> Result<ExitCode, UsageError> {
    if args.live.is_some() {
        return Err(UsageError(anyhow::anyhow!(
            "--live is for the controller and plant roles; the autopilot's flight is the host's to log and serve (run --live)"
        )));
    }
    let Some(spec) = args.link.mavlink() else {
        return Err(UsageError(anyhow::anyhow!(
            "--role autopilot needs a MAVLink link (mavlink+tcp:HOST:PORT or mavlink+serial:PATH), got {}",
            args.link
        )));
    };
    if !(args.connect_timeout.is_finite() && args.connect_timeout > 0.0) {
        return Err(UsageError(anyhow::anyhow!(
            "--connect-timeout must be a positive number of seconds"
        )));
    }
    let within = std::time::Duration::from_secs_f64(args.connect_timeout);
    if let Some(priority) = args.priority {
        if !(1..=99).contains(&priority) {
            return Err(UsageError(anyhow::anyhow!("--priority must be 1 to 99")));
        }
        let got = executive::rt::setup_current_thread(&executive::rt::RealtimeRequest {
            priority: Some(priority),
            cpu: Some(args.cpu.unwrap_or(0)),
            lock_memory: false,
        });
        for r in &got.refused {
            eprintln!("octohil board: real-time request refused: {r}");
        }
    }
    let misbehaviour = executive::autopilot::Misbehaviour {
        boot_s: args.boot_silence,
        silent_after_s: args.silent_after,
        garble_every: args.garble_every,
    };
    match executive::autopilot::run(spec, scenario, within, misbehaviour) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) => {
            eprintln!("octohil board: {e:#}");
            Ok(ExitCode::from(1))
        }
    }
}
