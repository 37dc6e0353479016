//! `octohil bench` and its hidden echo side: all in `executive::bench`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::UsageError;

#[derive(Args, Debug)]
pub(crate) struct BenchArgs {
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
    /// Interleaved rounds of cyclictest and the executive (each gets
    /// 1/R of the seconds); every ratio is the median over the rounds, with
    /// its min-max.
    #[arg(long, value_name = "R", default_value_t = executive::bench::rounds::DEFAULT_ROUNDS)]
    rounds: usize,
    /// Also replace the section between the markers in FILE (appended if it
    /// has none), leaving the rest of the file as it is.
    #[arg(long, value_name = "FILE")]
    write: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub(crate) struct BenchEchoArgs {
    /// The iceoryx2 namespace of the bench.
    #[arg(long)]
    run_id: String,
    /// CPU to run on.
    #[arg(long)]
    cpu: usize,
    /// Poll for each message in a window of this many µs around when it is
    /// due, as the roles do with polled hops (0: wait on events).
    #[arg(long, default_value_t = 0)]
    poll_us: u64,
    /// The pinging side's period [ns] (places the poll windows).
    #[arg(long, default_value_t = 1_000_000)]
    period_ns: u64,
}

/// `octohil bench`: all in [`executive::bench`].
pub(crate) fn bench_command(a: &BenchArgs) -> Result<ExitCode, UsageError> {
    use executive::bench;
    let fail = |e: bench::BenchError| UsageError(e.into());
    let exe = std::env::current_exe().map_err(|e| fail(bench::BenchError::Exe(e)))?;
    let options =
        bench::BenchOptions::new(exe, a.seconds, a.rounds, bench::command_line()).map_err(fail)?;
    let format = match (a.json, a.markdown) {
        (true, _) => bench::Format::Json,
        (_, true) => bench::Format::Markdown,
        _ => bench::Format::Table,
    };
    bench::bench_main(&options, format, a.write.as_deref()).map_err(fail)?;
    Ok(ExitCode::SUCCESS)
}

/// The echo side of `bench`'s raw round trip.
pub(crate) fn bench_echo_command(a: &BenchEchoArgs) -> Result<ExitCode, UsageError> {
    let polled = (a.poll_us > 0).then_some(executive::bench::round_trip::EchoPolling {
        period_ns: a.period_ns,
    });
    match executive::bench::round_trip::echo_main(&a.run_id, a.cpu, polled) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) => {
            eprintln!("octohil bench-echo: {e}");
            Ok(ExitCode::from(1))
        }
    }
}
