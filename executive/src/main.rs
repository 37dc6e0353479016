//! `octohil`: the command-line tool of the octorotor HIL bridge. It only
//! parses and dispatches: each subcommand's arguments and handler are in
//! `cli/`, and what they do is the library's.

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cli::UsageError;

/// Counts the cycle threads' allocations (see `rt::alloc_count`).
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

// Parsed once at start: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand, Debug)]
enum Command {
    /// Run the paper's scenario in one process, as fast as possible, and
    /// print its tracking metrics (Tables 4-6).
    Sim(cli::sim::SimArgs),
    /// The main job: the scenario in real time, with the plant and the
    /// controller as separate processes over iceoryx2 shared memory.
    Run(cli::run::RunArgs),
    /// (Started by `run`.) The plant process.
    #[command(hide = true)]
    Plant(cli::role::RoleArgs),
    /// (Started by `run`.) The controller process.
    #[command(hide = true)]
    Controller(cli::role::RoleArgs),
    /// A flight board, emulated: one side of the loop behind the octolink
    /// protocol on a serial link or a new pseudo-terminal (`--link pty`,
    /// whose path is the first line on stdout). Serves runs until stopped.
    Board(cli::board::BoardArgs),
    /// Table 4: FDSM with one parameter changed at a time, and extra rows,
    /// next to the paper's figures.
    Sweep(cli::batch::BatchArgs),
    /// Tables 5-6: the four controllers, with and without noise, next to the
    /// paper's figures.
    Compare(cli::batch::BatchArgs),
    /// A grid of sim runs from a campaign file, in shards a scheduler
    /// (Slurm) can run apart, merged exactly: `plan`, `run`, `merge`.
    Campaign(cli::campaign::CampaignArgs),
    /// Read MCAP logs back: the tracking metrics, timing and misses of the
    /// runs that wrote them, and the paper's figures as PNGs.
    Report(cli::report::ReportArgs),
    /// Work on log files: `log recover IN OUT` makes a complete, indexed
    /// copy of a log cut short; `log cat LOG` prints its messages as text
    Log(cli::log::LogArgs),
    /// Fly a recorded run again from its log, without its controller (or
    /// board): the plant re-integrated with the wrench applied in each
    /// cycle, the true state held to the logged one bit for bit (exit 0
    /// identical, 1 a difference, with the first cycle that differs).
    Replay(cli::replay::ReplayArgs),
    /// Test a board someone else wrote against io/PROTOCOL.md: play the
    /// host over LINK and run every named check (exit 0 all pass, 1 one
    /// fails, 2 no board to talk to).
    Conform(cli::conform::ConformArgs),
    /// Work with configuration files.
    Config(cli::config::ConfigArgs),
    /// Measure this host: the executive next to cyclictest and a raw
    /// iceoryx2 round trip, with the ratios; `run --afap` and the logger.
    ///
    /// One thing at a time: cyclictest then the executive in real time at
    /// 1 kHz, the same at 10 kHz, a raw iceoryx2 round trip in the
    /// executive's wake-up mode, `run --afap` (median of 3 runs; 1 run when
    /// --seconds is under 5), the logger at 10 kHz. Real-time measurements
    /// run SCHED_FIFO 80 on the last CPU.
    Bench(cli::bench::BenchArgs),
    /// (Started by `bench`.) The echo side of the raw iceoryx2 round trip.
    #[command(hide = true)]
    BenchEcho(cli::bench::BenchEchoArgs),
}

impl Command {
    /// Commands that read and print, own no socket, child or board, and
    /// have written their files before they print: `... | head` may end
    /// them as it ends `cat`.
    fn only_prints(&self) -> bool {
        matches!(
            self,
            Self::Sim(_)
                | Self::Sweep(_)
                | Self::Compare(_)
                | Self::Campaign(_)
                | Self::Report(_)
                | Self::Log(_)
                | Self::Replay(_)
                | Self::Config(_)
        )
    }
}

fn main() -> ExitCode {
    let cli: Cli = cli::parse();
    if cli.command.only_prints() {
        cli::quiet_on_closed_stdout();
    }
    let result = match &cli.command {
        Command::Sim(a) => cli::sim::sim_command(a),
        Command::Run(a) => cli::run::run_command(a),
        Command::Plant(a) => cli::role::role_command(a, false),
        Command::Controller(a) => cli::role::role_command(a, true),
        Command::Board(a) => cli::board::board_command(a),
        Command::Sweep(a) => cli::batch::batch_command(a, true),
        Command::Compare(a) => cli::batch::batch_command(a, false),
        Command::Campaign(a) => cli::campaign::campaign_command(a),
        Command::Report(a) => cli::report::report_command(a),
        Command::Log(a) => cli::log::log_command(a),
        Command::Replay(a) => cli::replay::replay_command(a),
        Command::Config(a) => cli::config::config_command(a),
        Command::Conform(a) => cli::conform::conform_command(a),
        Command::Bench(a) => cli::bench::bench_command(a),
        Command::BenchEcho(a) => cli::bench::bench_echo_command(a),
    };
    match result {
        Ok(code) => code,
        Err(UsageError(e)) => {
            eprintln!("octohil: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
