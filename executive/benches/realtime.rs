//! The executive against the host's own limits, measured side by side:
//! `cargo bench -p executive --bench realtime`, the same measurements as
//! `octohil bench --markdown` (all the code is in `executive::bench`; this
//! is a thin wrapper that measures the `octohil` binary cargo built).
//!
//! In one go, one thing at a time (never two at once on 2 vCPUs):
//!
//! 1. in interleaved rounds, cyclictest at 1 kHz, the executive in real
//!    time at 1 kHz and the executive with the spinning release, with the
//!    same priority, CPU and period: wake-up percentiles and the share of
//!    wake-ups later than T/2, and their ratios (medians over the rounds,
//!    with their spreads); then cyclictest and the executive at 10 kHz, for
//!    half the time;
//! 2. a raw iceoryx2 round trip between two processes (`octohil
//!    bench-echo` as the echo side), in the executive's wake-up mode
//!    (blocking ppoll, SCHED_FIFO, one CPU) and with one long wait, against
//!    the executive's state -> controller -> wrench round trip;
//! 3. `run --afap`: the real-time factor (median of a few runs);
//! 4. the logger at 10 kHz: drops and push cost.
//!
//! It prints the markdown section for BENCHMARKS.md (`octohil bench
//! --write BENCHMARKS.md` splices it in). cyclictest comes from Debian's
//! rt-tests (`apt-get install rt-tests`; without it those figures are null). Set `REALTIME_BENCH_SECONDS` to
//! shorten the runs (default 20 s at 1 kHz, half that at 10 kHz).
#![allow(missing_docs)]

use std::path::PathBuf;

use executive::bench::{measure, BenchOptions, DEFAULT_SECONDS};

fn main() {
    // cargo bench passes --bench; any other filter argument means "not me".
    if std::env::args().skip(1).any(|a| !a.starts_with("--")) {
        return;
    }
    let seconds: f64 = std::env::var("REALTIME_BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_SECONDS);
    let options = match BenchOptions::new(
        PathBuf::from(env!("CARGO_BIN_EXE_octohil")),
        seconds,
        executive::bench::rounds::DEFAULT_ROUNDS,
        format!("REALTIME_BENCH_SECONDS={seconds} cargo bench -p executive --bench realtime"),
    ) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("realtime bench: REALTIME_BENCH_SECONDS: {e}");
            std::process::exit(2);
        }
    };
    print!("{}", measure(&options).to_markdown());
}
